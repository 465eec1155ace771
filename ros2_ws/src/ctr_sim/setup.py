from glob import glob

from setuptools import find_packages, setup

package_name = 'ctr_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['ros_common/fastdds_profile.xml']},  # dds_defaults' Fast DDS library settings
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    # The ROS-free core (kinematics, env, vector_env); rclpy and the messages come from ROS, not pip.
    install_requires=['setuptools', 'numpy', 'PyYAML', 'gymnasium'],
    zip_safe=True,
    maintainer='CTR maintainers',
    maintainer_email='maintainer@example.com',
    description='Simulated concentric tube robot: dominant-stiffness kinematics and sim_node.',
    license='MIT',
    # colcon runs pytest only when pytest is declared here (see ROS2_WHEELS.md).
    extras_require={'test': ['pytest', 'hypothesis'], 'cosserat': ['numba']},  # numba: the compiled Cosserat plant
    entry_points={
        'console_scripts': [
            'sim_node = ctr_sim.driver.sim_node:main',
            'task_node = ctr_sim.task.task_node:main',
            'ctr_cli = ctr_sim.driver.cli:main',
        ],
    },
)
