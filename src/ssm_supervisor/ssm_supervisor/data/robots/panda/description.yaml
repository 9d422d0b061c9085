# Franka Emika Panda: the robot description of ssm_supervisor.robot_description (format: docs/robots.md).
# Every number cites its source (docs/parameters.md, "Franka Emika Panda").
name: panda
# example-robot-data's Panda (franka_ros URDF); the two finger joints are locked at neutral (closed).
urdf: {example_robot_data: panda}
base_frame: panda_link0

joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]

# Paper Table II (Scalera et al., Robotica 2024) = Franka "control parameters" page = libfranka rate_limiting.h.
# Units: rad, rad/s, rad/s^2, rad/s^3, Nm, Nm/s.
limits:
  q_min: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
  q_max: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
  dq_max: [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
  ddq_max: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
  dddq_max: [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]
  tau_max: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
  dtau_max: [1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0]

# Robot capsules (lab code of the authors, 2023 tree; docs/parameters.md "Capsules"), as extra Pinocchio
# operational frames: end point = parent_frame placement * translation (translation in the parent frame) [m].
# radius_m r_v: lab code 2023 rv = 0.125 for all four (a 2024 revision used 0.085/0.085/0.06/0.065).
# 1 base column: panda_link0 origin -> (0, 0, 0.333) (panda_link1 origin, fixed in the base)
# 2 upper arm: panda_link2 origin (shoulder) -> panda_link4 origin (elbow)
# 3 forearm: panda_link4 origin + R_link4 (-0.0825, 0, 0) -> panda_link5 origin (wrist)
# 4 wrist + hand: panda_link7 origin -> panda_link8 (flange) origin + 0.2 m along the flange z axis
capsules:
  - {name: base, radius_m: 0.125, a: {frame: panda_link0, translation: [0.0, 0.0, 0.0]}, b: {frame: panda_link0, translation: [0.0, 0.0, 0.333]}}
  - {name: upper_arm, radius_m: 0.125, a: {frame: panda_link2, translation: [0.0, 0.0, 0.0]}, b: {frame: panda_link4, translation: [0.0, 0.0, 0.0]}}
  - {name: forearm, radius_m: 0.125, a: {frame: panda_link4, translation: [-0.0825, 0.0, 0.0]}, b: {frame: panda_link5, translation: [0.0, 0.0, 0.0]}}
  - {name: hand, radius_m: 0.125, a: {frame: panda_link7, translation: [0.0, 0.0, 0.0]}, b: {frame: panda_link8, translation: [0.0, 0.0, 0.2]}}

flange_frame: panda_link8

# Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, "Dynamic identification of the Franka Emika Panda robot with
# retrieval of feasible parameters using penalty-based optimization", IEEE RA-L 4(4) 2019, supplementary tables
# VIII and IX (public model marcocognetti/FrankaEmikaPandaDynModel). Link frames are the modified-DH frames,
# which coincide with the URDF panda_link1..7 frames. com [m]; inertia about the COM
# [Ixx, Ixy, Ixz, Iyy, Iyz, Izz] [kg m^2]. The hand (0.73 kg) and fingers are not part of these links: the
# "gaz" inertials mode adds the URDF's hand + finger inertials to link 7.
# identified_inertials replace the URDF's on the bodies of the listed joints (inertials="gaz", the default);
# the fixed bodies the URDF merges into the last joint (hand, fingers) are added back.
default_inertials: gaz
identified_inertials:
  name: gaz
  mass: [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]
  com:
    - [3.875e-3, 2.081e-3, 0.0]
    - [-3.141e-3, -2.872e-2, 3.495e-3]
    - [2.7518e-2, 3.9252e-2, -6.6502e-2]
    - [-5.317e-2, 1.04419e-1, 2.7454e-2]
    - [-1.1953e-2, 4.1065e-2, -3.8437e-2]
    - [6.0149e-2, -1.4117e-2, -1.0517e-2]
    - [1.0517e-2, -4.252e-3, 6.1597e-2]
  inertia:
    - [0.70337, -1.39e-4, 6.772e-3, 0.70661, 1.9169e-2, 9.117e-3]
    - [7.962e-3, -3.925e-3, 1.0254e-2, 2.811e-2, 7.04e-4, 2.5995e-2]
    - [3.7242e-2, -4.761e-3, -1.1396e-2, 3.6155e-2, -1.2805e-2, 1.083e-2]
    - [2.5853e-2, 7.796e-3, -1.332e-3, 1.9552e-2, 8.641e-3, 2.8323e-2]
    - [3.5549e-2, -2.117e-3, -4.037e-3, 2.9474e-2, 2.29e-4, 8.627e-3]
    - [1.964e-3, 1.09e-4, -1.158e-3, 4.354e-3, 3.41e-4, 5.433e-3]
    - [1.2516e-2, -4.28e-4, -1.196e-3, 1.0027e-2, -7.41e-4, 4.815e-3]

# Gravity [m/s^2] (lab code: 9.81, docs/parameters.md "Supervisory controller", "torques").
gravity_m_s2: 9.81

friction:
  # Gaz et al. 2019 sigmoid (same source as above):
  # tau_f,i = phi1_i / (1 + exp(-phi2_i (dq_i + phi3_i))) - phi1_i / (1 + exp(-phi2_i phi3_i))
  gaz:
    phi1: [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]
    phi2: [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336]
    phi3: [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526]
  # Paper eq. (3): tau_f = F_v dq + f_c sign(dq). The paper does not publish F_v and f_c. Derived here as the
  # least-squares fit of F_v dq + f_c sign(dq) to the Gaz sigmoid above over dq in [-dq_max, dq_max]
  # (2001 uniform samples, dq = 0 excluded), rounded to 4 significant digits; test_robot_model.py recomputes it.
  viscous_coulomb:
    F_v: [0.07398, 0.07456, 0.05097, 0.1622, 0.05470, 0.01029, 0.03015]   # [Nm s/rad]
    f_c: [0.1584, 0.3242, 0.2441, 0.3899, 0.3214, 0.1333, 0.2287]         # [Nm]
