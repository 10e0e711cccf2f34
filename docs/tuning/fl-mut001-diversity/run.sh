#!/usr/bin/env bash
# The screen of fl-mut001-diversity written down in EXPERIMENTS.md section 5
# ("Behavioural diversity with the lower mutation rate"): tuning seeds
# 101-110, one at a time, each finished seed's row kept here as seed-N.csv
# (docs/tuning/screen.sh, which this screen's loop became). Its rows are
# read against docs/tuning/fl-mut001.csv by compare.py only when all ten
# are here.
#
#   bash docs/tuning/fl-mut001-diversity/run.sh [OUT]   (OUT default: out/fl-mut001-diversity)
exec bash "$(dirname "$0")/../screen.sh" fl-mut001-diversity 101 110 "$@"
