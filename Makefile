# agsim: `make demo` runs the thesis experiments end to end, `make test` runs every test.
# Both set up a fresh Debian 12 machine first (idempotent: setup/setup.sh).
.PHONY: all setup build demo test bench show lint clean image image-test

all: build

setup:
	@bash setup/setup.sh

build: setup

demo: setup
	@bash tools/in_env.sh tools/demo.sh $(ARGS)

test: setup
	@bash tools/run_tests.sh

bench: setup
	@bash tools/in_env.sh tools/bench.sh

show: setup
	@bash tools/in_env.sh rosrun agsim_description show --out out/show.png

# the container image (docker/Dockerfile; docker where an engine answers, podman otherwise)
image:
	@bash tools/image.sh build

image-test:
	@bash tools/image.sh test

clean:
	rm -rf build devel install out
