from setuptools import find_packages, setup

package_name = "mrm_hw_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_hw_bridge']),
        ('share/mrm_hw_bridge', ['package.xml']),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="python-can bridge to joint-torque-sensor modules (mrm and CiA 402 protocols).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'can_bridge = mrm_hw_bridge.nodes.can_bridge:main',
        ],
        # python-can backend: the UDP loopback bus on 127.0.0.1 (mrm_emulator is registered by the simulator package)
        "can.interface": [
            "mrm_loopback = mrm_hw_bridge.loopback_bus:LoopbackUdpBus",
        ],
    },
)
