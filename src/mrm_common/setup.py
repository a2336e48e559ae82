import os
from glob import glob

from setuptools import find_packages, setup

package_name = "mrm_common"
# The repository's config/ tree (robots, scenarios, params, CAN DBC, DDS profile) is installed
# under share/mrm_common/config; mrm_common.scenario.config_dir() finds it through the ament index.
_here = os.path.dirname(os.path.abspath(__file__))
_config = os.path.relpath(os.path.join(_here, "..", "..", "config"), _here)


def _config_files():
    out = {}
    for path in sorted(glob(os.path.join(_config, "**", "*"), recursive=True)):
        if os.path.isfile(path):
            rel = os.path.relpath(os.path.dirname(path), _config)
            out.setdefault(os.path.normpath(os.path.join("share", package_name, "config", rel)), []).append(path)
    return list(out.items())


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/mrm_common']),
        ('share/mrm_common', ['package.xml']),
    ] + _config_files(),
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
