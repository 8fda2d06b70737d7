from glob import glob

from setuptools import find_packages, setup

package_name = "pneumatic_joint_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.xml")),
        ("share/" + package_name + "/config/params", glob("config/params/*.yaml")),
        ("share/" + package_name + "/config/trajectories", glob("config/trajectories/*.yaml")),
        ("share/" + package_name + "/trajectories", glob("trajectories/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/params", glob("params/*.yaml")),
        ("share/" + package_name + "/foxglove", glob("foxglove/*.json")),
    ],
    install_requires=["setuptools"],
    tests_require=["pytest"],
    zip_safe=True,
    maintainer="Pneumatic joint developers",
    maintainer_email="dev@pneumatic-joint.invalid",
    description="Experiment, suite, report and demo of the pneumatic joint stack; its config.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "experiment = pneumatic_joint_bringup.experiment:main",
        "live_view = pneumatic_joint_bringup.live_view:main",
        "report = pneumatic_joint_bringup.report.cli:main",
        "run_client = pneumatic_joint_bringup.run_client:main",
        "suite = pneumatic_joint_bringup.suite:main",
    ]},
)
