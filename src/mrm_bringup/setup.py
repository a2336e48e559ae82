from glob import glob

from setuptools import find_packages, setup

package_name = "mrm_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_bringup']),
        ('share/mrm_bringup', ['package.xml']),
        ('share/mrm_bringup/launch', glob('launch/*.launch.py')),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="Jazzy launch files and the composed control process of the mrm node graph.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["control_graph = mrm_bringup.control_graph:main"]},
)
