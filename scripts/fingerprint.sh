#!/usr/bin/env bash
# Fingerprint of everything cube3 computes that a refactor or a speed-up must
# not change: every unit's vector files at fixed seeds (synthetic, with
# non-default widths, and captured from scenes/phantom.toml), the whole-PRP
# set, and the images and unit counts of every model on every example scene
# (plus MinIP / x-ray / first-opaque variants) at several angles.
#
#   scripts/fingerprint.sh make DIR              write the fingerprint into DIR
#   scripts/fingerprint.sh compare BASE NEW      compare two fingerprints
#   scripts/fingerprint.sh check [BASE]          build, fingerprint into out/fp-new, compare
#                                                with BASE (default out/fp-base)
#
# Typical use: `git stash; scripts/fingerprint.sh make out/fp-base; git stash pop;
# scripts/fingerprint.sh check`. `compare` exits 1 when anything differs. The rtl
# images, the reports' unit counts and every vector file must be identical byte for
# byte; an f64 model's image may differ by at most one grey level (`cube3 diff`
# names the largest pixel distance), and compare says where.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/cube3}

die() { echo "fingerprint: $*" >&2; exit 2; }

make_fp() {
    local out=$1
    [ -x "$BIN" ] || die "$BIN is not built (cargo build --release -p cube3-cli)"
    rm -rf "$out"
    mkdir -p "$out/vectors" "$out/images"
    local v="$out/vectors"
    # Synthetic vectors of every listed unit at two seeds.
    for u in $("$BIN" vectors --list | awk '{print $1}'); do
        "$BIN" vectors --unit "$u" --count 300 --seed 1 --out "$v/$u-s1" >/dev/null
        "$BIN" vectors --unit "$u" --count 300 --seed 7 --out "$v/$u-s7" >/dev/null
    done
    # Non-default widths and variants (the Makefile's hdl-sim sets and more).
    "$BIN" vectors --unit trilin --count 500 --seed 2 --voxel-bits 12 --weight-bits 6 --guard-bits 2 \
        --z-quant trunc --x-quant half-even --y-quant half-up --out "$v/trilin-v12" >/dev/null
    "$BIN" vectors --unit trilin --count 300 --seed 3 --voxel-bits 4 --weight-bits 3 --guard-bits 0 --out "$v/trilin-v4" >/dev/null
    "$BIN" vectors --unit trilin --internal --count 300 --seed 3 --out "$v/trilin-internal" >/dev/null
    "$BIN" vectors --unit rpc_tree --internal --leaves 16 --count 200 --seed 4 --out "$v/rpc_tree-internal" >/dev/null
    for op in max min sum first; do
        "$BIN" vectors --unit rpc_op --op $op --count 300 --seed 1 --out "$v/rpc_op-$op" >/dev/null
    done
    "$BIN" vectors --unit rpc_op --op sum --sample-bits 4 --out "$v/rpc_op-sum-s4" >/dev/null
    "$BIN" vectors --unit classify --sample-bits 12 --sample-frac 4 --out "$v/classify-s12" >/dev/null
    "$BIN" vectors --unit shade --count 300 --seed 2 --gradient 26 --sample-bits 12 --shininess 64 --rsqrt-bits 8 --out "$v/shade-g26" >/dev/null
    "$BIN" vectors --unit cfb_addr --modules 64 --count 300 --seed 1 --out "$v/cfb_addr-64" >/dev/null
    "$BIN" vectors --unit template --shear-bits 12 --slice-bits 8 --count 300 --seed 1 --out "$v/template-s12" >/dev/null
    # Captured from a scene's frame, and the whole-PRP set.
    for u in trilin abc10 shade classify rpc_node rpc_tree template cfb_addr; do
        "$BIN" vectors --unit "$u" --from-scene scenes/phantom.toml --count 300 --seed 1 --out "$v/scene-$u" >/dev/null
    done
    local g
    g=$(mktemp -d)
    for m in 6 26; do
        sed -e "s/^method = \"10\"/method = \"$m\"/" scenes/phantom.toml > "$g/phantom-n$m.toml"
        "$BIN" vectors --unit "abc$m" --from-scene "$g/phantom-n$m.toml" --count 300 --seed 1 --out "$v/scene-abc$m" >/dev/null
        "$BIN" vectors --unit shade --from-scene "$g/phantom-n$m.toml" --count 300 --seed 1 --out "$v/scene-shade-n$m" >/dev/null
    done
    rm -rf "$g"
    "$BIN" vectors --unit prp --from-scene scenes/phantom.toml --out "$v/prp-phantom" >/dev/null
    "$BIN" vectors --unit prp --from-scene scenes/default-unlit.toml --row 100 --out "$v/prp-unlit" >/dev/null

    # Images and unit counts: every example scene, every model, several angles.
    local scenes=(scenes/*.toml)
    local tmp
    tmp=$(mktemp -d)
    for proj in minip xray; do
        sed -e '/^\[render\]/,$d' scenes/mip.toml > "$tmp/$proj.toml"
        printf '[render]\nprojection = "%s"\n' "$proj" >> "$tmp/$proj.toml"
        scenes+=("$tmp/$proj.toml")
    done
    sed -e '/^\[render\]/,$d' scenes/mip.toml > "$tmp/first-opaque.toml"
    printf '[render]\nprojection = "first-opaque"\nthreshold = 90\n' >> "$tmp/first-opaque.toml"
    scenes+=("$tmp/first-opaque.toml")
    for sc in "${scenes[@]}"; do
        local name
        name=$(basename "$sc" .toml)
        for rot in scene 0,0,0 70,20,0 30,60,10 90,0,45; do
            local ra=()
            [ "$rot" = scene ] || ra=(--rotate "$rot")
            for m in rtl sheared-f64 true3d volren; do
                local stem="$out/images/$name-${rot//,/_}-$m"
                "$BIN" render --scene "$sc" "${ra[@]}" --model "$m" --out "$stem.png" --report "$stem.json" >/dev/null
                # Counts only: drop the timings.
                jq -S 'walk(if type == "object" then with_entries(select(.key | test("seconds|stages|_ms$") | not)) else . end) | del(.frames[]?.image)' "$stem.json" > "$stem.counts.json"
                rm "$stem.json"
            done
        done
    done
    rm -rf "$tmp"
    (cd "$out" && find . -type f ! -name SHA256SUMS | LC_ALL=C sort | xargs sha256sum > SHA256SUMS)
    echo "fingerprint: $(wc -l < "$out/SHA256SUMS") files in $out"
}

compare_fp() {
    local a=$1 b=$2 bad=0 grey=0 same=0 added removed
    [ -f "$a/SHA256SUMS" ] || die "$a has no SHA256SUMS (not a fingerprint)"
    [ -f "$b/SHA256SUMS" ] || die "$b has no SHA256SUMS (not a fingerprint)"
    # A file only in NEW (a new scene, a new unit) is an addition, reported
    # but not a change; a file missing from NEW is a change.
    removed=$(comm -23 <(awk '{print $2}' "$a/SHA256SUMS" | LC_ALL=C sort) <(awk '{print $2}' "$b/SHA256SUMS" | LC_ALL=C sort))
    added=$(comm -13 <(awk '{print $2}' "$a/SHA256SUMS" | LC_ALL=C sort) <(awk '{print $2}' "$b/SHA256SUMS" | LC_ALL=C sort))
    if [ -n "$removed" ]; then
        echo "MISSING from $b:"; echo "$removed" | head -20; bad=1
    fi
    if [ -n "$added" ]; then
        echo "added in $b ($(echo "$added" | wc -l) files, not compared):"; echo "$added" | head -10
    fi
    while read -r sum f; do
        local other
        other=$(awk -v f="$f" '$2 == f {print $1}' "$b/SHA256SUMS")
        [ -n "$other" ] || continue
        if [ "$sum" = "$other" ]; then same=$((same + 1)); continue; fi
        case "$f" in
            ./images/*-rtl.png|*.json|*.hex)
                echo "DIFFERS (must be identical): $f"; bad=1 ;;
            *.png)
                local d
                d=$("$BIN" diff "$a/$f" "$b/$f" | awk '/largest pixel distance/ {print $4}')
                # One grey level in one channel is 1/255 = 0.0039.
                if awk -v d="$d" 'BEGIN { exit !(d <= 0.0040) }'; then
                    echo "within one grey level (largest distance $d): $f"; grey=$((grey + 1))
                else
                    echo "DIFFERS (largest pixel distance $d): $f"; bad=1
                fi ;;
            *) echo "DIFFERS: $f"; bad=1 ;;
        esac
    done < "$a/SHA256SUMS"
    echo "fingerprint: $same identical, $grey f64 images within one grey level, status $([ $bad = 0 ] && echo same || echo CHANGED)"
    return $bad
}

case "${1:-}" in
    make) [ $# = 2 ] || die "usage: $0 make DIR"; make_fp "$2" ;;
    compare) [ $# = 3 ] || die "usage: $0 compare BASE NEW"; compare_fp "$2" "$3" ;;
    check)
        base=${2:-out/fp-base}
        cargo build --release -q -p cube3-cli
        make_fp out/fp-new
        compare_fp "$base" out/fp-new ;;
    *) die "usage: $0 make DIR | compare BASE NEW | check [BASE]" ;;
esac
