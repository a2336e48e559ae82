from setuptools import find_packages, setup

package_name = "mrm_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_tools']),
        ('share/mrm_tools', ['package.xml']),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="The mrm command line: lockstep sim, launcher, CAN bench, replay, report and benchmarks; launch files.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'mrm = mrm_tools.cli:main'
        ],
    },
)
