"""Install the seating_planner ament_python package (ros2/examples jazzy style)."""

from glob import glob

from setuptools import find_packages
from setuptools import setup

package_name = 'seating_planner'

setup(
    name=package_name,
    # Keep equal to <version> in package.xml (checked by test/test_package_metadata.py).
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + package_name + '/config/scenarios',
         sorted(glob('config/scenarios/*.yaml'))),
        ('share/' + package_name + '/config/scenarios/verified',
         sorted(glob('config/scenarios/verified/*.yaml'))),
        ('share/' + package_name + '/config/scenarios/verified_small',
         sorted(glob('config/scenarios/verified_small/*.yaml'))),
        ('share/' + package_name + '/config/parts',
         sorted(glob('config/parts/*.yaml') + glob('config/parts/*.dxf')
                + glob('config/parts/*.svg'))),
    ],
    python_requires='>=3.11',
    install_requires=['numpy', 'scipy', 'osqp', 'PyYAML', 'ezdxf', 'svgelements'],
    extras_require={
        'verify': ['mujoco'],
        'plot': ['matplotlib'],
        # colcon runs pytest only for a package that declares it here (tests_require
        # is ignored by current setuptools); without it `colcon test` ran 0 tests.
        'test': ['pytest', 'shapely'],
    },
    zip_safe=True,
    maintainer='Seating Planner Maintainers',
    maintainer_email='seating-planner@example.com',
    description='Plans pushes that seat a planar part against the fixels of a fixture.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'seating-planner = seating_planner.cli:main',
            'seating_planner_node = seating_planner.ros.node:main',
        ],
    },
)
