from setuptools import find_packages, setup

package_name = "mrm_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_sim']),
        ('share/mrm_sim', ['package.xml']),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="Pinocchio emulation of joint-torque-sensor robot modules and the human, plus the sim_bridge and module_emulator nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'sim_bridge = mrm_sim.nodes.sim_bridge:main',
            'module_emulator = mrm_sim.nodes.module_emulator:main',
        ],
        # python-can backend: can.Bus(interface="mrm_emulator", scenario=..., ...)
        "can.interface": [
            "mrm_emulator = mrm_sim.module_emulator.bus:EmulatorBus",
        ],
    },
)
