cmake_minimum_required(VERSION 3.16)
project(ssm_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Skeleton.msg"
  "msg/Skeletons.msg"
  "msg/SafetyStatus.msg"
  "msg/TaskStatus.msg"
  "msg/AlphaTransition.msg"
  "msg/ScalingPreview.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
