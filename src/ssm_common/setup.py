"""ament_python package: installable with pip (editable) and with colcon (see package.xml)."""

from setuptools import find_packages, setup

NAME = "ssm_common"


setup(
    name=NAME,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={NAME: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{NAME}"]),
        (f"share/{NAME}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="SSM cell maintainers",
    maintainer_email="maintainers@ssm-cell.invalid",
    description="The cell's shared ROS I/O layer: node parameters, node shell, ROS time, CDR, real time.",
    license="Apache-2.0",
)
