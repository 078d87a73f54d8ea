#!/usr/bin/env bash
# make demo (until the full demo lands): show the robot above the tank in offscreen RViz.
set -e
mkdir -p out
rosrun agsim_description show --out out/show.png
