#!/usr/bin/env bash
# The same small run on "two machines": this CPU's glibc math (the default variant) and glibc's other one (FMA,
# AVX2 and AVX-512 masked by GLIBC_TUNABLES), side by side. Usage, from a checkout with make install done:
#   bash docs/results/determinism/probe.sh TASK MATH [OUT]     # MATH: libm | portable
# prints whether evolution.parquet (less wall_s) and online.parquet are byte-identical between the two.
set -euo pipefail
task=$1 math=$2 out=${3:-outputs/determinism}
for v in default nofma; do
  rm -rf "$out/$task/$math/$v"
  if [ $v = nofma ]; then tun=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F; else tun=; fi
  GLIBC_TUNABLES=$tun .venv/bin/plasticrl task="$task" evolution.trials=2 evolution.generations=10 evaluation.progress=false \
    threads=1 evaluation.math="$math" hydra.run.dir="$out/$task/$math/$v" > /dev/null &
done
wait
.venv/bin/python - "$out/$task/$math" <<'PY'
import sys
import pandas as pd
root = sys.argv[1]
ev = [pd.read_parquet(f"{root}/{v}/evolution.parquet").drop(columns=["wall_s"]) for v in ("default", "nofma")]
on = [pd.read_parquet(f"{root}/{v}/online.parquet") for v in ("default", "nofma")]
diff = ev[0].compare(ev[1])
final = [o[o["agent"] == "rule_final"]["return"].mean() for o in on]
print(f"{root}: evolution equal {diff.empty} (first differing row {None if diff.empty else int(diff.index[0])}), "
      f"online equal {on[0].equals(on[1])}; rule_final's mean return {final[0]:.2f} / {final[1]:.2f}")
PY
