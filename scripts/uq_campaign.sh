#!/bin/sh
# The posterior sampling campaign of a case (default reference/xiao2018): plan its
# study_posterior.ini, run every draw on the local pool (every core; set UQ_JOBS),
# merge, and copy the merged u_input.ini into the case, where `gearqual run` reads it
# while the case's model.ini is the one the draws came from (docs/study-format.md,
# "Posterior campaigns"). For a cluster, replace the run step by
# `gearqual study slurm DIR --wait`. Called by `make uq-campaign`.
set -eu
CASE=${1:-reference/xiao2018}
GEARQUAL=${GEARQUAL:-./gearqual}
WORK=${UQ_WORK:-/tmp/gearqual-uq-campaign}
JOBS=${UQ_JOBS:-}
rm -rf "$WORK"
"$GEARQUAL" study plan "$CASE/study_posterior.ini" -o "$WORK/plan"
start=$(date +%s)
# exit 1: a run failed (the merge names it); a draw whose checks fail is an ok run
"$GEARQUAL" study run "$WORK/plan" ${JOBS:+-j "$JOBS"} -q || echo "uq-campaign: some runs failed (see the merge)"
# exit 1 also when a draw's checks failed, which is what draws of a failing case do
"$GEARQUAL" study merge "$WORK/plan" -o "$WORK/merged" -q || true
test -f "$WORK/merged/u_input.ini" || { echo "uq-campaign: no u_input.ini written" >&2; exit 1; }
cp "$WORK/merged/u_input.ini" "$CASE/u_input.ini"
echo "uq-campaign: $CASE/u_input.ini written ($(grep '^ok = ' "$CASE/u_input.ini") of $(grep '^planned = ' "$CASE/u_input.ini") runs ok, $(( $(date +%s) - start )) s); the study report is $WORK/merged/report.pdf"
