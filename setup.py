from glob import glob

from setuptools import find_packages, setup

package_name = "gear_rig"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/launch", glob("launch/*.py")),
    ],
    zip_safe=True,
    maintainer="gear_rig maintainers",
    maintainer_email="gear-rig@example.com",
    description="Virtual test rig for geared rotor systems (ROS 2 Jazzy).",
    license="Apache-2.0",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [
            "gear-rig = gear_rig.cli:main",
            "sim = gear_rig.ros.sim_node:main",
            "replay = gear_rig.ros.replay_node:main",
            "monitor = gear_rig.ros.monitor_node:main",
            "multi_rig = gear_rig.ros.multi_rig:main",
        ],
    },
)
