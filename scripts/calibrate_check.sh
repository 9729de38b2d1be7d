#!/bin/sh
# Reproducibility of a case's calibration (make calibrate-check): run
# `gearqual calibrate CASE` from the priors (the case's [calibration] search, no
# hand step) and compare what it writes with the committed CASE/model.ini:
# every calibrated value to 4 significant digits, and its cost against the cost
# of the committed values under the same objective (`--posterior-only`
# evaluates them), and whether the written file is byte for byte the committed one.
# Prints the wall and CPU time of the run. Exit 0 when the
# committed model is what the command writes, 1 otherwise, 2 on a failed run.
set -u
CASE=${1:-reference/xiao2018}
BIN=${GEARQUAL:-build/gearqual}
# CALIB_CHECK_OUT=DIR keeps the run's files (model.ini, its reports, the progress log) in DIR
if [ -n "${CALIB_CHECK_OUT:-}" ]; then
    OUT=$CALIB_CHECK_OUT
    mkdir -p "$OUT" || exit 2
else
    OUT=$(mktemp -d)
    trap 'rm -rf "$OUT"' EXIT
fi
echo "calibrate-check: $BIN calibrate $CASE (from the priors) ..."
/usr/bin/time -f "%e %U %S" -o "$OUT/time" "$BIN" calibrate "$CASE" -o "$OUT/model.ini" >"$OUT/log" 2>"$OUT/err"
rc=$?
if [ $rc -ne 0 ] && [ $rc -ne 1 ]; then
    tail -5 "$OUT/err" >&2
    echo "calibrate-check: the calibration failed (exit $rc)" >&2
    exit 2
fi
tail -1 "$OUT/err" | grep -q "time budget" && echo "calibrate-check: note: the run was cut by its time budget"
"$BIN" calibrate "$CASE" --posterior-only --quiet -o "$OUT/committed.ini" >/dev/null 2>"$OUT/err2" || {
    cat "$OUT/err2" >&2
    exit 2
}
# GNU time writes "Command exited with non-zero status N" first when the exit is not 0
read wall user sys <<EOT
$(tail -n 1 "$OUT/time")
EOT
python3 - "$OUT/model.ini.calibration.json" "$OUT/committed.ini.calibration.json" "$wall" "$user" "$sys" <<'PY'
import json, sys
new, old = (json.load(open(p)) for p in sys.argv[1:3])
wall, user, sysc = (float(x) for x in sys.argv[3:6])
bad = 0
print("%-18s %12s %12s  %s" % ("parameter", "command", "committed", ""))
for a, b in zip(new["parameters"], old["parameters"]):
    sa, sb = "%.4g" % a["calibrated"], "%.4g" % b["calibrated"]
    same = sa == sb
    bad += not same
    print("%-18s %12s %12s  %s" % (a["name"], sa, sb, "" if same else "DIFFERS"))
print("cost: command %.6g, committed %.6g (same objective)" % (new["cost"], old["cost"]))
print("max |f - f*|/f*: command %.3f %%, committed %.3f %%" % (100 * new["max_rel_error"], 100 * old["max_rel_error"]))
print("time: %.1f s wall, %.1f s CPU (user %.1f + sys %.1f)" % (wall, user + sysc, user, sysc))
if bad:
    print("calibrate-check: FAIL: %d value(s) of the committed model.ini differ from what the command writes" % bad)
# the committed values are the command's values as written to model.ini (7 significant
# digits), so the committed cost differs from the command's by that rounding (about 1e-9
# relative here); 1e-6 relative is far above the rounding and far below any real difference
if new["cost"] > old["cost"] * (1 + 1e-6):
    print("calibrate-check: FAIL: the command's cost is higher than the committed one")
    bad += 1
sys.exit(1 if bad else 0)
PY
rc=$?
if cmp -s "$OUT/model.ini" "$CASE/model.ini"; then
    echo "calibrate-check: the command wrote $CASE/model.ini byte for byte"
else
    echo "calibrate-check: note: the written file differs from $CASE/model.ini in its text (values agree as above)"
fi
exit $rc
