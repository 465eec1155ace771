from glob import glob

from setuptools import setup

package_name = 'ctr_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/rviz', glob('rviz/*.rviz')),
        ('share/' + package_name + '/foxglove', glob('foxglove/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='CTR maintainers',
    maintainer_email='maintainer@example.com',
    description='Launch files, parameter files, RViz and Foxglove layouts of the concentric tube robot.',
    license='MIT',
    extras_require={'test': ['pytest']},
)
