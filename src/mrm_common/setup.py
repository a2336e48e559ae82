from glob import glob

from setuptools import find_packages, setup

package_name = "mrm_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_common']),
        ('share/mrm_common', ['package.xml']),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="Shared ROS-free pieces of mrm: errors, signal types, scenario schema, bag I/O, safety supervisor.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            
        ],
    },
)
