#!/usr/bin/env bash
# Prints the level of the core's build that glibc's loader takes on this CPU (glibc-hwcaps,
# CMakeLists.txt): x86-64-v4, x86-64-v3 or x86-64 (the baseline build), as the loader itself
# reports its levels (ld.so --help, GLIBC_TUNABLES applied), not as the core says. Anything that
# is not x86-64 Linux prints "other". Used by install_space.sh and pip_package.sh.
#   hwcaps_level.sh           the level
#   hwcaps_level.sh --masks   the GLIBC_TUNABLES values those tests load the core under, one a
#                             line: none (the best level), off AVX-512 (v3), off AVX2 too (baseline)
set -euo pipefail
if [ "${1:-}" = --masks ]; then
  printf '%s\n' "" "glibc.cpu.hwcaps=-AVX512F" "glibc.cpu.hwcaps=-AVX512F,-AVX2"
  exit 0
fi
ld=/lib64/ld-linux-x86-64.so.2
if [ "$(uname -m)" != x86_64 ] || [ ! -x "$ld" ]; then echo other; exit 0; fi
supported="$("$ld" --help | sed -n 's/^ *\(x86-64-v[34]\) (supported.*/\1/p')"
for level in x86-64-v4 x86-64-v3; do
  if grep -qx "$level" <<< "$supported"; then echo "$level"; exit 0; fi
done
echo x86-64
