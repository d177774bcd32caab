#!/usr/bin/env bash
# Reruns every figure of docs/stability.md; results land in results/stability/<run>/.
# Usage: bash docs/stability/run.sh [RUN...]   (default: all runs; about 5 minutes)
set -euo pipefail
cd "$(dirname "$0")/../.."
export OPENBLAS_NUM_THREADS=1

# Noise, the ADC and stiction are not differentiable; the analysis switches them off.
LINEAR=(--set balance.noise_std=0 --set balance.lsb=0 --set plant.friction=false
        --set controller.friction_model=0)
FORCE_LOOP=(--break "balance.w_meas[1:6] -> controller.w_meas[1:6]")

# The controller's sample (s): drives get its demand ramp over drive_substeps 0.5 ms steps.
rate() {
    local sample=$1
    local substeps=$2
    local args="--step controller=$sample --step freeflight=$sample --set controller.drive_substeps=$substeps"
    for j in 1 2 3 4 5 6; do args+=" --set act$j.demand_period=$sample"; done
    echo "$args"
}

run() {
    local name=$1; shift
    if [[ ${#SELECTED[@]} -gt 0 && ! " ${SELECTED[*]} " =~ " $name " ]]; then return; fi
    echo "== $name"
    cosim "$@" --out "results/stability/$name"
}

SELECTED=("$@")
C3=scenarios/case3-realistic.yaml
C1=scenarios/case1-realistic.yaml
run case3-1k       margins "$C3" --at 0.01 --horizon 32 "${LINEAR[@]}" "${FORCE_LOOP[@]}"
run case3-1k-t0.06 margins "$C3" --at 0.06 --horizon 32 "${LINEAR[@]}" "${FORCE_LOOP[@]}"
# shellcheck disable=SC2046
run case3-500      margins "$C3" --at 0.01 --horizon 16 "${LINEAR[@]}" $(rate 0.002 4) "${FORCE_LOOP[@]}"
# shellcheck disable=SC2046  # (the averaging window must fit in the 0.5 ms sample)
run case3-2k       margins "$C3" --at 0.01 --horizon 64 "${LINEAR[@]}" $(rate 0.0005 1) \
    --set balance.average_over=5e-4 --set controller.balance_average_over=5e-4 "${FORCE_LOOP[@]}"
run case1-1k       margins "$C1" --at 0.01 --horizon 32 "${LINEAR[@]}" "${FORCE_LOOP[@]}"
run case3-thesis   margins scenarios/case3-thesis-ideal.yaml --at 0.001 --horizon 16 "${FORCE_LOOP[@]}"
run case1-thesis   margins scenarios/case1-thesis-ideal.yaml --at 0.001 --horizon 16 "${FORCE_LOOP[@]}"
