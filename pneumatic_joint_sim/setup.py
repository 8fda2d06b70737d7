from glob import glob

from setuptools import find_packages, setup

package_name = "pneumatic_joint_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/params", glob("params/*.yaml")),
    ],
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=True,
    maintainer="Pneumatic joint developers",
    maintainer_email="dev@pneumatic-joint.invalid",
    description="Simulated pneumatic swivel joint and its ROS 2 plant node.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "plant = pneumatic_joint_sim.plant_node:main",
    ]},
)
