#!/bin/sh
# Builds and runs examples/c with only a C compiler against an installed
# libfhgpc: `pkg-config` mode uses fhgpc.pc, `plain` mode the compiler line
# shown in the README.
set -eu
mode=$1 prefix=$2 src=$3 out=$4
cc=${CC:-cc}
for f in "$src"/*.c; do
  exe="$out/$(basename "$f" .c)-$mode"
  if [ "$mode" = pkg-config ]; then
    # shellcheck disable=SC2046
    $cc -std=c99 -pedantic -Wall -Wextra -Werror -o "$exe" "$f" \
      $(PKG_CONFIG_PATH="$prefix/lib/pkgconfig" pkg-config --cflags --libs fhgpc) -lm
  else
    $cc -std=c99 -pedantic -Wall -Wextra -Werror -I"$prefix/include" -o "$exe" "$f" -L"$prefix/lib" -lfhgpc -lm
  fi
  LD_LIBRARY_PATH="$prefix/lib" "$exe"
done
