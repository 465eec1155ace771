# The workspace on a full ROS 2 Jazzy install: the same packages, built with plain colcon.
#   docker build -f docker/Dockerfile -t ctr:jazzy .      (from the repository root)
#   docker run --rm -it ctr:jazzy ros2 run ctr_sim sim_node
# Steps mirror scripts/setup.sh: system ROS instead of wheels, rosdep for the package.xml keys,
# pip only for the Python packages that have no apt package here, with the pins of
# requirements/python.txt. No Docker engine runs on the development machines, so this file is
# kept step-for-step equal to what the scripts run and test there.
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_BREAK_SYSTEM_PACKAGES=1 \
    PIP_NO_CACHE_DIR=1

WORKDIR /ws
COPY requirements/ /ws/requirements/
COPY ros2_ws/src/ /ws/src/

# System and ROS dependencies named in the package.xml files (rosdep keys). The pip-type keys
# (torch, gymnasium, mcap, mcap-ros2-support) would install unpinned versions (torch: a CUDA build):
# they are skipped and pinned below.
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-pip \
    && rosdep update --rosdistro jazzy \
    && rosdep install --from-paths src --ignore-src --rosdistro jazzy -y --skip-keys "python3-pytorch-pip python3-gymnasium-pip mcap-ros2-support" \
    && rm -rf /var/lib/apt/lists/*

# Non-apt Python dependencies, same pins as requirements/python.txt (numpy, PyYAML, pytest,
# hypothesis and matplotlib come from apt via rosdep so that they match the ROS binaries).
RUN grep -E '^(torch|gymnasium|mcap|mcap-ros2-support|pytest-timeout|stable-baselines3)==' requirements/python.txt > /tmp/pins.txt \
    && pip3 install --extra-index-url https://download.pytorch.org/whl/cpu -r /tmp/pins.txt

RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --event-handlers console_cohesion- \
    && rm -rf build log

COPY docker/entrypoint.sh /ctr_entrypoint.sh
RUN chmod +x /ctr_entrypoint.sh
ENTRYPOINT ["/ctr_entrypoint.sh"]
CMD ["ros2", "run", "ctr_sim", "sim_node"]
