from setuptools import find_packages, setup

package_name = "mrm_control"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_control']),
        ('share/mrm_control', ['package.xml']),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="Fuzzy nonzero-sum-game joint controllers, the intention estimator and the recorder (rclpy nodes over ROS-free cores).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'joint_controller = mrm_control.nodes.joint_controller:main',
            'intention_estimator = mrm_control.nodes.intention_estimator:main',
            'recorder = mrm_control.nodes.recorder:main'
        ],
    },
)
