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

# Versions: the image has ros:jazzy's Python 3.12 and apt's numpy 1.26 (the ROS binaries are built
# against them, and an extension built against numpy 1 does not load under numpy 2), while the
# development machines test Python 3.11 with numpy 2.2.6 (requirements/python.txt). That pairing is
# NOT tested here (no Docker engine); tests/test_container_recipe.py checks what can be checked
# without one: every pin is installed, every rosdep key exists, compose uses the bringup files.
# System and ROS dependencies named in the package.xml files (rosdep keys). The torch key
# (python3-torch: apt's build) and the pip-type keys (gymnasium, mcap-ros2-support) would install
# other versions than the tested ones (an unpinned pip torch is a CUDA build): they are skipped and
# pinned below.
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-pip \
    && rosdep update --rosdistro jazzy \
    && rosdep install --from-paths src --ignore-src --rosdistro jazzy -y --skip-keys "python3-torch python3-gymnasium-pip mcap-ros2-support" \
    && rm -rf /var/lib/apt/lists/*

# Every other pin of requirements/python.txt (torch CPU build, gymnasium, mcap, optuna, sqlalchemy,
# numba, onnx, stable-baselines3, the test tools, ...): what the tests and the experiments import.
# Not from pip, because apt has them matching the ROS binaries (via rosdep or the ros:jazzy image):
# numpy, PyYAML, matplotlib, tqdm, pytest, hypothesis (package.xml keys) and colcon's own
# colcon-common-extensions, catkin-pkg, empy, lark.
RUN grep -v -E '^(numpy|PyYAML|matplotlib|tqdm|pytest|hypothesis|colcon-common-extensions|catkin-pkg|empy|lark)==' requirements/python.txt \
        | grep -E '^[A-Za-z0-9_.-]+==' | sort -u > /tmp/pins.txt \
    && pip3 install --extra-index-url https://download.pytorch.org/whl/cpu -r /tmp/pins.txt

RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --event-handlers console_cohesion- \
    && rm -rf build log

COPY docker/entrypoint.sh /ctr_entrypoint.sh
RUN chmod +x /ctr_entrypoint.sh
ENTRYPOINT ["/ctr_entrypoint.sh"]
CMD ["ros2", "run", "ctr_sim", "sim_node"]
