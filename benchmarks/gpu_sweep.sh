#!/usr/bin/env bash
# Sweep throughput on a GPU: the prepared device check for issue 4 (aim: at least 1,000 designs
# of 5 simulated seconds per minute on one H100). Run from the repository root, e.g. with the
# device tool:  run(command="bash benchmarks/gpu_sweep.sh", timeout_s=420)
#
# Batches of 1, 256 and 4096 `da` designs (clearance 8-12 mm), 5 s simulated each, metrics over
# the last 0.5 s, float64; prints compile and run time separately, steps, and designs of 5
# simulated s per minute for each batch (benchmarks/bench_sweep.py); then, if time remains, what
# saving outputs costs per step at batch 4096 (final window only, as sweeps save; none; the whole
# run, which may not fit in memory and then says so). Ends within ~6 minutes, leaving time to rerun:
# bench_sweep.py skips a batch size that its estimate puts past --budget, and `timeout` stops
# the rest; every figure is printed as it comes and kept in $OUT/gpu_sweep.log.
#
# Needs no network: the device image has jax (CUDA), diffrax, equinox, lineax, optimistix,
# xarray, tqdm and scipy. drilljax runs from this checkout (PYTHONPATH); tomli_w, which drilljax
# imports but this benchmark never calls (it writes case TOML), is stubbed if it is missing.
set -uo pipefail
export PYTHONUNBUFFERED=1
export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
if ! python3 -c "import tomli_w" 2>/dev/null; then
    mkdir -p /tmp/drilljax-shim
    printf 'def dumps(*args, **kwargs):\n    raise NotImplementedError("tomli_w is not installed here")\n' \
        > /tmp/drilljax-shim/tomli_w.py
    export PYTHONPATH="$PYTHONPATH:/tmp/drilljax-shim"
fi
LOG="${OUT:-/tmp}/gpu_sweep.log"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>&1 | tee "$LOG"
python3 -c "import jax, diffrax, equinox; print('jax', jax.__version__, 'diffrax', diffrax.__version__, \
'equinox', equinox.__version__, jax.devices())" 2>&1 | tee -a "$LOG"
timeout -k 10 360 python3 benchmarks/bench_sweep.py --duration 5 --window 0.5 --batches 1 256 4096 \
    --saving-batch 4096 --budget 330 --scaling 0.5 "$@" 2>&1 | tee -a "$LOG"
echo "exit ${PIPESTATUS[0]}" | tee -a "$LOG"
