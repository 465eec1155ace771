import glob

from setuptools import find_packages, setup

package_name = 'ctr_policy'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    # Shipped training configs (ctr_policy.learning.recipes.shipped_config): --config paper_table2
    package_data={'ctr_policy.learning': ['configs/*.yaml'], 'ctr_policy.fitting': ['template_tubes.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # Shipped policies (policy_paths.default_policy_path): share/ctr_policy/policies/paper<n>.pt
        ('share/' + package_name + '/policies', sorted(glob.glob('policies/*.pt'))),
    ],
    # The ROS-free core (learner, evaluation, bags); rclpy and the messages come from ROS, not pip.
    install_requires=['setuptools', 'numpy', 'PyYAML', 'torch', 'gymnasium', 'tqdm', 'tensorboard', 'matplotlib', 'mcap', 'mcap-ros2-support', 'optuna', 'sqlalchemy', 'ctr_sim'],
    zip_safe=True,
    maintainer='CTR maintainers',
    maintainer_email='maintainer@example.com',
    description='DDPG + HER learner and policy nodes for concentric tube robot control.',
    license='MIT',
    # colcon runs pytest only when pytest is declared here (see ROS2_WHEELS.md).
    # onnx: the optional ONNX export of the deployed policy (ctr_policy.deploy.onnx_policy; policy_node uses NumPy).
    extras_require={'test': ['pytest'], 'onnx': ['onnx', 'onnxruntime'], 'compiled': ['numba']},
    entry_points={
        'console_scripts': [
            'policy_node = ctr_policy.nodes.policy_node:main',
            'ctr = ctr_policy.cli.ctr:main',
            'trainer_node = ctr_policy.nodes.trainer_node:main',
            'recorder_node = ctr_policy.nodes.bag_recorder:main',
        ],
    },
)
