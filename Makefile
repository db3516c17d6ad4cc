# BIRS — one-command setup, build, test and demo on a fresh Debian 12 machine.
#   make demo    install what is missing, build, run the paper's scenario headless
#   make test    install what is missing, build, run every pytest and rostest case
#   make test-quick   the unit tests only (no ROS master): the developer's loop
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV := $(ROOT)/.venv
STAMPS := $(ROOT)/build/.stamps
# The venv is made from Debian's /usr/bin/python3 with its site packages, so rospy,
# numpy and scipy come from Debian and only PyPI-only packages live in the venv.
export PATH := $(VENV)/bin:$(PATH)
export ROS_HOME := $(ROOT)/build/ros_home
# Bytecode goes to one tree in build/ rather than __pycache__ beside the sources: every node
# starts faster (~0.1 s CPU each, eight at once on start-up) and src/ stays clean.
unexport PYTHONDONTWRITEBYTECODE
export PYTHONPYCACHEPREFIX := $(ROOT)/build/pycache
# roslaunch imports distutils; setuptools' stand-in for it costs every roslaunch 0.2 s
export SETUPTOOLS_USE_DISTUTILS := stdlib

APT_PACKAGES := \
  catkin rosbash librostest-dev ros-message-generation ros-message-runtime \
  ros-std-msgs ros-geometry-msgs ros-nav-msgs ros-sensor-msgs ros-std-srvs \
  ros-visualization-msgs ros-actionlib-msgs ros-move-base-msgs ros-tf2-msgs ros-diagnostic-msgs \
  python3-rospy python3-roslaunch python3-rostest rosout python3-rosservice \
  python3-rostopic python3-rosnode python3-rosbag python3-tf2-ros \
  python3-nav-msgs python3-sensor-msgs python3-std-srvs python3-geometry-msgs \
  python3-visualization-msgs python3-actionlib python3-tf2-geometry-msgs python3-diagnostic-msgs \
  python3-numpy python3-scipy python3-networkx python3-lxml python3-yaml \
  python3-matplotlib python3-pil python3-pytest python3-pytest-xdist python3-venv python3-pip python3-distutils \
  libstd-msgs-dev libgeometry-msgs-dev libnav-msgs-dev libactionlib-msgs-dev \
  rviz xvfb imagemagick \
  chromium chromium-driver python3-selenium

CATKIN_INPUTS := $(shell find $(ROOT)/src -name package.xml -o -name CMakeLists.txt -o -name setup.py \
  -o -name '*.msg' -o -name '*.srv' -o -name '*.action' -o -name '*.c' 2>/dev/null | grep -v '^$(ROOT)/src/CMakeLists.txt$$')

.PHONY: setup build test test-quick demo bench clean help
help:
	@echo "make setup | build | test | test-quick | demo | bench | clean"

setup: $(STAMPS)/apt $(STAMPS)/venv $(STAMPS)/catkin

# Only touches apt when a package is missing, so a second run does nothing.
$(STAMPS)/apt: Makefile
	@mkdir -p $(STAMPS)
	@missing=$$(dpkg-query -W -f='$${Package} $${Status}\n' $(APT_PACKAGES) 2>/dev/null \
	    | awk '$$NF=="installed"{print $$1}' | sort | comm -13 - <(tr ' ' '\n' <<<"$(APT_PACKAGES)" | grep . | sort)); \
	if [ -n "$$missing" ]; then \
	  echo "setup: installing Debian packages: $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	@touch $@

$(STAMPS)/venv: requirements.txt constraints.txt $(STAMPS)/apt
	@[ -x $(VENV)/bin/python3 ] || /usr/bin/python3 -m venv --system-site-packages $(VENV)
	@echo "setup: pip install -r requirements.txt (numpy pinned to Debian's)"
	@$(VENV)/bin/pip install -q --disable-pip-version-check -r requirements.txt -c constraints.txt
	@$(VENV)/bin/python3 -c "import ifcopenshell, pybullet, rospy, scipy" >/dev/null
	@touch $@

$(STAMPS)/catkin: $(CATKIN_INPUTS) $(STAMPS)/venv
	@echo "setup: catkin_make"
	@cd $(ROOT) && catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON > build/catkin_make.log 2>&1 \
	  || { tail -40 build/catkin_make.log; echo "setup: catkin_make failed (full log: build/catkin_make.log)"; exit 1; }
	@touch $@

build: setup

test: setup
	@bash $(ROOT)/tests/run_all.sh

test-quick: setup
	@bash $(ROOT)/tests/run_all.sh --unit-only

demo: setup
	@bash $(ROOT)/tools/with_ros.sh python3 $(ROOT)/tools/demo.py --out $(ROOT)/out/demo

bench: setup
	@for b in $(ROOT)/bench/*.py; do echo "== $$b"; bash $(ROOT)/tools/with_ros.sh python3 $$b || exit 1; done

clean:
	rm -rf $(ROOT)/build $(ROOT)/devel $(ROOT)/out
