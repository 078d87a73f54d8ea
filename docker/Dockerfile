# agsim in a container: Debian 12 + the same setup script that the README and CI run.
#   docker build -f docker/Dockerfile -t agsim .
#   docker run --rm -v "$PWD/out:/agsim/out" agsim make demo     # RViz renders offscreen (Xvfb)
#   docker run --rm agsim make test
FROM debian:12
ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8
RUN apt-get update && apt-get install -y --no-install-recommends make git ca-certificates sudo \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /agsim
# packages first, so editing the source does not redo the apt layer
COPY setup/debian-packages.txt setup/requirements.txt /agsim/setup/
RUN apt-get update && grep -v '^\s*#' setup/debian-packages.txt | sed '/^\s*$/d' \
    | xargs apt-get install -y --no-install-recommends && rm -rf /var/lib/apt/lists/*
COPY . /agsim
RUN rm -rf build devel .venv out && bash setup/setup.sh
CMD ["make", "demo"]
