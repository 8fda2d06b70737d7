# The README's commands. Each sets the checkout up on first use (tools/setup_env.sh) and is a
# fast no-op afterwards.
SHELL := /bin/bash
ENV := source tools/ros_env.sh &&

.PHONY: setup demo test lint soak bench clean

setup:
	@tools/setup_env.sh

demo: setup
	@$(ENV) python -m pneumatic_joint_bringup.demo $(ARGS)

test: setup
	@$(ENV) ruff check . && tools/run_tests.sh $(ARGS)

lint: setup
	@$(ENV) ruff check .

soak: setup
	@$(ENV) python -m pytest -m soak $(ARGS)

bench: setup
	@$(ENV) python -m bench $(ARGS)

clean:
	rm -rf build install log
