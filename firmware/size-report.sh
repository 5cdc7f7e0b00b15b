#!/usr/bin/env bash
# Flash / static-RAM report of the release firmware, and the core's share.
#
#   bash firmware/size-report.sh            # from anywhere
#
# Builds three release ELFs:
#   full         the firmware as shipped (both solves, envelope checks)
#   no-envelope  `--features no-envelope`: the solves only (no envelope
#                checks, no embedded envelope file)
#   baseline     `--features baseline`: same runtime, printing and stack
#                painting, but no dualrub-core code (the solves return an
#                opaque error and the model is never built; no envelope)
# and prints Berkeley text/data/bss of each (flash = text + data, static
# RAM = data + bss), the differences (full - no-envelope = the envelope's
# share: check code, libm trigonometry, the embedded file; no-envelope -
# baseline = the solves' share of the core), the largest
# statics and the largest functions. Uses arm-none-eabi-size/-nm when present
# (apt package binutils-arm-none-eabi), else the host's readelf/nm, which read
# ARM ELF files as well.
set -euo pipefail
cd "$(dirname "$0")"

TARGET=thumbv7em-none-eabihf
ELF=target/$TARGET/release/dualrub-firmware
OUT=target/size-report
mkdir -p "$OUT"

rustup target add "$TARGET" >/dev/null 2>&1 || true

cargo build --release -q --features baseline
cp "$ELF" "$OUT/baseline.elf"
cargo build --release -q --features no-envelope
cp "$ELF" "$OUT/no-envelope.elf"
cargo build --release -q
cp "$ELF" "$OUT/full.elf"

if command -v arm-none-eabi-nm >/dev/null; then NM=arm-none-eabi-nm; else NM=nm; fi

# text data bss of an ELF, Berkeley convention (text = allocated read-only
# sections incl. vector table and rodata; data = allocated, writable, with
# contents; bss = allocated, writable, no contents).
sizes() {
  if command -v arm-none-eabi-size >/dev/null; then
    arm-none-eabi-size -B "$1" | awk 'NR == 2 { print $1, $2, $3 }'
  else
    local t=0 d=0 b=0 typ size flg
    # Section rows: [Nr] Name Type Addr Off Size ES Flg ...; .data is
    # counted as data even when empty (then it has no W flag).
    while read -r typ size flg; do
      case "$flg" in *A*) ;; *) continue ;; esac
      size=$((16#$size))
      if [ "$typ" = NOBITS ]; then b=$((b + size))
      elif [[ "$flg" == *W* ]]; then d=$((d + size))
      else t=$((t + size)); fi
    done < <(readelf -S -W "$1" | sed -n 's/^ *\[ *[0-9]*\] *//p' |
             awk 'NF >= 7 { print $2, $5, $7 }')
    echo "$t $d $b"
  fi
}

read -r ft fd fb < <(sizes "$OUT/full.elf")
read -r bt bd bb < <(sizes "$OUT/baseline.elf")
read -r nt nd nb < <(sizes "$OUT/no-envelope.elf")

kib() { awk -v b="$1" 'BEGIN { printf "%.1f KiB", b / 1024 }'; }
row() { printf '%-26s %9s %9s %9s   %-11s %s\n' "$@"; }

echo "== dualrub-firmware release ($TARGET, -C target-cpu=cortex-m7)"
row "" text data bss flash static-RAM
row "full" "$ft" "$fd" "$fb" "$(kib $((ft + fd)))" "$(kib $((fd + fb)))"
row "no-envelope (solves)" "$nt" "$nd" "$nb" "$(kib $((nt + nd)))" "$(kib $((nd + nb)))"
row "baseline (no core)" "$bt" "$bd" "$bb" "$(kib $((bt + bd)))" "$(kib $((bd + bb)))"
row "core share (full - base)" "$((ft - bt))" "$((fd - bd))" "$((fb - bb))" \
  "$(kib $((ft + fd - bt - bd)))" "$(kib $((fd + fb - bd - bb)))"
row "envelope (full - no-env)" "$((ft - nt))" "$((fd - nd))" "$((fb - nb))" \
  "$(kib $((ft + fd - nt - nd)))" "$(kib $((fd + fb - nd - nb)))"
row "solves (no-env - base)" "$((nt - bt))" "$((nd - bd))" "$((nb - bb))" \
  "$(kib $((nt + nd - bt - bd)))" "$(kib $((nd + nb - bd - bb)))"
if [ -f data/envelope.bin ]; then
  echo "   (the envelope share includes the embedded data/envelope.bin: $(wc -c < data/envelope.bin) bytes)"
fi
echo
verdict() { if [ "$1" -le "$2" ]; then echo met; else echo "NOT met"; fi; }
echo "budgets (issue): flash <= 128 KiB: $(verdict $((ft + fd)) 131072)," \
  "static RAM <= 160 KiB: $(verdict $((fd + fb)) 163840)"

echo
echo "== largest statics (full; bytes, symbol)"
"$NM" -C -S --size-sort "$OUT/full.elf" | awk '$3 ~ /^[bBdD]$/' | tail -5 |
  while read -r _ size _ name; do printf '%9d  %s\n' "$((16#$size))" "$name"; done

echo
echo "== largest functions/rodata (full; bytes, symbol) — after LTO, core code"
echo "   inlined into dualrub_firmware::solve64/solve32/init_model is counted there"
"$NM" -C -S --size-sort "$OUT/full.elf" | awk '$3 ~ /^[tTrR]$/' | tail -15 |
  while read -r _ size _ name; do printf '%9d  %s\n' "$((16#$size))" "${name:0:110}"; done

echo
echo "== text by crate (full; symbol-name attribution)"
declare -A bycrate=()
while read -r _ size kind name; do
  case "$kind" in t | T | r | R) ;; *) continue ;; esac
  case "$name" in
    *dualrub_core* | dualrub_firmware::solve64* | dualrub_firmware::solve32* | dualrub_firmware::init_model*)
      c="dualrub-core (incl. inlined into solve64/32, init_model)" ;;
    libm::*) c="libm" ;;
    *nalgebra* | *num_complex* | *microfft*) c="nalgebra/num-complex/microfft" ;;
    core::* | "<core::"* | "<&"* | compiler_builtins* | __aeabi* | "<f64 as core"* | "<f32 as core"* | "<u"*" as core"* | "<i"*" as core"*)
      c="core::fmt/num + compiler-builtins" ;;
    *) c="runtime, firmware, other" ;;
  esac
  bycrate[$c]=$(( ${bycrate[$c]:-0} + 16#$size ))
done < <("$NM" -C -S "$OUT/full.elf" | awk 'NF >= 4')
for c in "${!bycrate[@]}"; do printf '%9d  %s\n' "${bycrate[$c]}" "$c"; done | sort -rn
