# agsim in a container: Debian 12 plus the project's own set-up (setup/setup.sh, what CI runs).
# Stages: deps (the Debian packages of setup/debian-packages.txt), runtime (the image: the venv and
# the catkin build), test (runs `make test`; built only on request, never part of the image).
#   make image        # tools/image.sh: docker if an engine answers, else podman; prints the size
#   make image-test   # the same, then the test stage
# By hand (docker/README.md): docker build --secret id=ca,src=/etc/ssl/certs/ca-certificates.crt \
#   -f docker/Dockerfile --target runtime -t agsim .
ARG BASE=debian:12
FROM ${BASE} AS deps
ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8
WORKDIR /agsim
# the package list alone first, so editing the source does not redo this layer; no manuals,
# documentation (copyright files stay) or message translations, as in Debian's slim images
COPY setup/debian-packages.txt /agsim/setup/
RUN printf '%s\n' 'path-exclude /usr/share/doc/*' 'path-include /usr/share/doc/*/copyright' \
      'path-exclude /usr/share/man/*' 'path-exclude /usr/share/info/*' 'path-exclude /usr/share/locale/*' \
      > /etc/dpkg/dpkg.cfg.d/agsim-slim \
 && apt-get update \
 && grep -v '^\s*#' setup/debian-packages.txt | sed '/^\s*$/d' \
    | xargs apt-get install -y -q --no-install-recommends make ca-certificates \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/debconf/*-old /var/log/apt /var/log/dpkg.log

FROM deps AS runtime
# the build context (.dockerignore keeps out .git and every build output of the host)
COPY . /agsim
# pip trusts the host's certificate authorities (build secret "ca"), keeps no download cache
RUN --mount=type=secret,id=ca \
    if [ -f /run/secrets/ca ]; then export PIP_CERT=/run/secrets/ca; fi \
 && PIP_NO_CACHE_DIR=1 bash setup/setup.sh \
 && rm -rf /root/.cache /tmp/*
# setup/env.sh for every command: devel space, venv, and a ROS_HOSTNAME that resolves (see README)
ENTRYPOINT ["/agsim/docker/entrypoint.sh"]
CMD ["make", "demo"]

FROM runtime AS test
# a failing build stage leaves nothing behind: print each failing JUnit record before failing
RUN make test || { for f in $(grep -rl '<failure' build/test_results); do echo "== $f"; \
      grep -A25 '<failure' "$f" | head -60; done; exit 1; }

# the default target of a plain `docker build`: the runtime image, without the tests
FROM runtime
