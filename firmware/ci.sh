#!/usr/bin/env bash
# Firmware CI: regenerate the embedded envelope file with the host CLI,
# build the Cortex-M7 firmware (no_std core, no allocator), run it under QEMU
# (mps2-an500, semihosting), require exit status 0 and `status ok`, print the
# output and, if given, save it to $1; then compare the printed r_h/r_l and
# envelope verdicts with the host's (tests/tests/envelope_firmware.rs: f64
# <= 1e-9 relative, f32 <= 1e-3, verdicts and conditions equal).
#
#   bash firmware/ci.sh [OUTPUT_FILE]
#
# Works on a fresh machine with only a stable Rust toolchain (no nightly):
# adds the thumbv7em-none-eabihf target and, if missing, installs QEMU with
# apt (root, or sudo). Environment:
#   FIRMWARE_SIZE_REPORT=0   skip the size report (default: print it)
#   FIRMWARE_RUN_TIMEOUT     seconds for the QEMU run (default 120)
#   FIRMWARE_ENVELOPE=0      build with the committed data/envelope.bin
#                            (default: regenerate it with the host first)
#   FIRMWARE_COMPARE=0       skip the host comparison (.ci/run runs it as
#                            its own step)
set -euo pipefail

out_arg=${1:-}
# Resolve the output path against the caller's directory before cd.
if [ -n "$out_arg" ]; then
  case "$out_arg" in /*) out=$out_arg ;; *) out=$PWD/$out_arg ;; esac
else
  out=
fi
cd "$(dirname "$0")"
export CARGO_TERM_COLOR=never
TARGET=thumbv7em-none-eabihf
ELF=target/$TARGET/release/dualrub-firmware
timeout_s=${FIRMWARE_RUN_TIMEOUT:-120}

say() { echo "--- firmware: $*"; }

say "rust target $TARGET"
if ! rustup target list --installed | grep -qx "$TARGET"; then
  rustup target add "$TARGET"
fi

if ! command -v qemu-system-arm >/dev/null; then
  say "installing qemu-system-arm"
  SUDO=
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends qemu-system-arm >/dev/null
fi
qemu-system-arm --version | head -n 1

if [ "${FIRMWARE_ENVELOPE:-1}" != 0 ]; then
  say "envelope file: dualrub envelope export (host, release)"
  # From the root workspace (the firmware's .cargo/config.toml would make
  # the host build for the Cortex-M7).
  (cd .. && cargo run --release -q -p dualrub -- envelope export --from-sweep \
     --margin 5% --samples 64 --precision f32 -o firmware/data/envelope.bin)
  say "probe records: dualrub simulate --probe-record, envelope probe-record (host, release)"
  # 656 samples at fs ~ 2.05 omega1 Hz: 10.2 bins between the closest tones.
  for p in 800:1640 885:1815 1065:2185; do
    (cd .. && cargo run --release -q -p dualrub -- simulate --omega "${p%%:*}" --fs "${p##*:}" \
       --probe-samples 656 --probe-record "firmware/data/probe-${p%%:*}.bin" >/dev/null)
  done
  # The unstable middle branch at 1111 rad/s: synthesised from its
  # harmonic-balance coefficients (a time integration cannot stay there).
  (cd .. && cargo run --release -q -p dualrub -- envelope probe-record --omega 1111 \
     --branch middle --fs 2280 --samples 656 -o firmware/data/probe-1111.bin >/dev/null)
  if command -v git >/dev/null && git rev-parse --git-dir >/dev/null 2>&1 &&
     ! git diff --quiet -- data/envelope.bin; then
    say "note: data/envelope.bin differs from the committed file (host numerics changed); using the new one"
  fi
fi

say "build (release)"
cargo build --release

if [ "${FIRMWARE_SIZE_REPORT:-1}" != 0 ]; then
  say "size report"
  bash size-report.sh
fi

say "run under QEMU (timeout ${timeout_s}s)"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
set +e
# The runner (qemu-system-arm ... -kernel) comes from .cargo/config.toml.
timeout "$timeout_s" cargo run --release -q </dev/null >"$log" 2>&1
rc=$?
set -e
cat "$log"
if [ -n "$out" ]; then
  cp "$log" "$out"
  say "output saved to $out"
fi

if [ "$rc" = 124 ]; then
  say "FAIL: QEMU run timed out after ${timeout_s}s"; exit 1
fi
if [ "$rc" != 0 ]; then
  say "FAIL: firmware exited with status $rc"; exit 1
fi
for key in r_h_f64 r_l_f64 iterations_f64 stack_f64 r_h_f32 stack_f32 \
           envelope_bytes stack_env_load stack_env_check verdict_0 \
           measure_0 stack_measure clearance_grid_healthy_above_delta; do
  if ! grep -q "^$key " "$log"; then
    say "FAIL: no '$key' line in the output"; exit 1
  fi
done
if ! grep -qx "status ok" "$log"; then
  say "FAIL: no 'status ok' line"; exit 1
fi

if [ "${FIRMWARE_COMPARE:-1}" != 0 ]; then
  say "compare with the host (dualrub solve / dualrub envelope check)"
  (cd .. && DUALRUB_FIRMWARE_OUT="$log" cargo test -q --workspace \
     --test envelope_firmware -- --include-ignored --nocapture)
fi
say "ok"
