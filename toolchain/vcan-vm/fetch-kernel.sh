#!/usr/bin/env bash
# Fetches Debian's generic amd64 kernel (it has CAN as modules; the host's kernel has none) into
# OUT without installing it: apt-get download + dpkg -x, keeping only vmlinuz, the four CAN modules
# and the virtio and 9p modules that the native-mode VM mounts the host's root with (init-native),
# decompressed (busybox insmod cannot read .ko.xz/.ko.zst). Cached: a second call is a no-op.
# Usage: fetch-kernel.sh OUT     -> OUT/vmlinuz, OUT/modules/<module>.ko, OUT/version, and
#                                   OUT/modules/load-order (the modules in the order both inits load them)
set -euo pipefail
out=$1
mods=(can can-raw can-dev vcan   # load order: vcan needs can-dev; can-raw needs can
      virtio_ring virtio virtio_pci_modern_dev virtio_pci_legacy_dev virtio_pci 9pnet 9pnet_virtio netfs fscache 9p)
ok=1
for m in "${mods[@]}"; do [[ -f "$out/modules/$m.ko" ]] || ok=0; done
# Written on every call, so that a cached kernel takes a changed list too.
write_order() { printf '%s\n' "${mods[@]}" >"$out/modules/load-order"; }
[[ -f "$out/vmlinuz" && $ok == 1 ]] && { write_order; exit 0; }

dl="$out/dl"
rm -rf "$dl"; mkdir -p "$dl" "$out/modules"
# apt-get download needs package lists: a fresh machine may have none yet.
resolve() { apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/{print $2; exit}'; }
pkg=$(resolve || true)
if [[ -z "$pkg" ]]; then
  echo "vcan-vm: no package lists, running apt-get update once" >&2
  apt-get update -qq >/dev/null 2>&1 || { echo "vcan-vm: apt-get update failed (need root or network)" >&2; exit 1; }
  pkg=$(resolve)
fi
[[ -n "$pkg" ]] || { echo "vcan-vm: cannot resolve linux-image-amd64 to a kernel package" >&2; exit 1; }
echo "vcan-vm: fetching $pkg (Debian kernel with CAN modules, about 70 MB once)" >&2
# apt's sandbox user cannot write into our folder when run as root: say nothing about it.
(cd "$dl" && apt-get download "$pkg" 2>&1 | grep -v -e '^W: Download is performed unsandboxed' >&2) || true
deb=$(ls "$dl"/*.deb 2>/dev/null | head -1)
[[ -n "$deb" ]] || { echo "vcan-vm: apt-get download $pkg failed" >&2; exit 1; }
dpkg -x "$deb" "$dl/x"
kver=$(ls "$dl/x/lib/modules" | head -1)
cp "$dl/x/boot/vmlinuz-$kver" "$out/vmlinuz.tmp"
for m in "${mods[@]}"; do
  f=$(find "$dl/x/lib/modules/$kver" -name "$m.ko" -o -name "$m.ko.xz" -o -name "$m.ko.zst" -o -name "$m.ko.gz" | head -1)
  [[ -n "$f" ]] || { echo "vcan-vm: $pkg has no $m module" >&2; exit 1; }
  case "$f" in
    *.xz)  xz -dc "$f" >"$out/modules/$m.ko" ;;
    *.zst) zstd -qdc "$f" >"$out/modules/$m.ko" ;;
    *.gz)  gzip -dc "$f" >"$out/modules/$m.ko" ;;
    *)     cp "$f" "$out/modules/$m.ko" ;;
  esac
done
write_order
echo "$pkg $kver" >"$out/version"
mv "$out/vmlinuz.tmp" "$out/vmlinuz"
rm -rf "$dl"   # 400 MB unpacked; only ~12 MB is kept
echo "vcan-vm: kernel $kver cached in $out" >&2
