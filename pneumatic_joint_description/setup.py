from glob import glob

from setuptools import find_packages, setup

package_name = "pneumatic_joint_description"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/joints", glob("joints/*.yaml")),
        ("share/" + package_name + "/robots", glob("robots/*.yaml")),
        ("share/" + package_name + "/plants", glob("plants/*.yaml")),
        ("share/" + package_name + "/params", glob("params/*.yaml")),
    ],
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=True,
    maintainer="Pneumatic joint developers",
    maintainer_email="dev@pneumatic-joint.invalid",
    description="Joint profiles (one YAML file per joint), robot descriptions, their loaders.",
    license="Apache-2.0",
)
