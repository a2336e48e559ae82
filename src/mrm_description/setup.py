from glob import glob

from setuptools import find_packages, setup

package_name = "mrm_description"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_description']),
        ('share/mrm_description', ['package.xml']),
        # the shipped URDFs (python -m mrm_description.urdf_files regenerates them; a test checks they are current)
        ('share/mrm_description/urdf', sorted(glob('urdf/*.urdf'))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mrm developers",
    maintainer_email="mrm-dev@example.org",
    description="The mrm robot description: module-chain files to RobotSpec, URDF and the Pinocchio model.",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
