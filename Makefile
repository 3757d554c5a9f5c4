# privnav: set-up, demo and tests. Every target sets up first, idempotently.
PY      := .venv/bin/python
PIP     := .venv/bin/pip
STAMP   := .venv/.privnav-installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
# A 2-core machine: keep BLAS/OMP from oversubscribing during tests.
export OMP_NUM_THREADS ?= 2

.PHONY: setup system demo test test-slow lint format clean

setup: system $(STAMP)

# System libraries: EGL/Mesa for offscreen rendering, OSMesa as fallback, libusb for open3d.
SYSTEM_PKGS := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libusb-1.0-0 libgomp1
system:
	@missing=$$(for p in $(SYSTEM_PKGS); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages: $$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv .venv
	$(PIP) install -q --upgrade pip
	# torch first, alone, so pip takes the pinned CPU build and never a CUDA one.
	$(PIP) install -q torch==2.13.0
	$(PIP) install -q -e ".[test]"
	$(PIP) install -q --no-deps pyrender==0.1.45
	touch $(STAMP)

demo: setup
	$(PY) -m envs.cli scene tour --seed 0 --out out/demo

lint: setup
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .

format: setup
	.venv/bin/ruff format .
	.venv/bin/ruff check --fix .

test: setup lint
	$(PY) -m pytest -q

test-slow: setup
	$(PY) -m pytest -q -m slow

clean:
	rm -rf .venv out .pytest_cache
