#!/usr/bin/env bash
# Host side of the vcan scenarios: packs an initramfs (busybox, the CAN modules, can-utils, the
# project's binaries, the scenario scripts), boots Debian's kernel under qemu, and turns the "@@"
# status lines of the console into a result file in run_tests.sh's format:
#   vcan-<scenario>: N passed, M failed
# With --host the same scenarios run natively on this machine's vcan0 (no VM).
# With --native-vm the VM boots with this machine's own root file system (9p, read-only) and
# BUILD_ROOT (read-write) and runs `make vcan-results HOST=1` in a chroot of it: the native mode,
# tested on a kernel that has vcan (init-native).
#
# Usage: run.sh --out FILE [--vm-dir DIR] [--timeout S] [--host] [--bin FILE]... SCENARIO...
#        run.sh --out FILE --native-vm --repo DIR --build-root DIR [--vm-dir DIR] [--timeout S] SCENARIO...
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=""; vmdir=build/vm; limit=""; host=0; native=0; repo=""; build_arg=""; bins=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --vm-dir) vmdir=$2; shift 2 ;;
    --timeout) limit=$2; shift 2 ;;
    --host) host=1; shift ;;
    --native-vm) native=1; shift ;;
    --repo) repo=$2; shift 2 ;;
    --build-root) build_arg=$2; shift 2 ;;
    --bin) bins+=("$2"); shift 2 ;;
    --) shift; break ;;
    -*) echo "run.sh: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
scens=("$@")
[[ -n "$out" && ${#scens[@]} -gt 0 ]] ||
  { echo "usage: run.sh --out FILE [--host | --native-vm --repo DIR --build-root DIR] [--bin F]... SCENARIO..." >&2; exit 2; }
mkdir -p "$vmdir" "$(dirname "$out")"
vmdir=$(cd "$vmdir" && pwd)
# Each mode its own console log: the native-mode VM runs the host mode inside it, in the same folder.
console="$vmdir/console.log"; first=vm
[[ $host == 1 ]] && { console="$vmdir/host-console.log"; first=host; }
if [[ $native == 1 ]]; then
  console="$vmdir/native-vm-console.log"; first="native-vm host"
  [[ -n "$repo" && -n "$build_arg" ]] || { echo "run.sh: --native-vm needs --repo and --build-root" >&2; exit 2; }
  repo=$(cd "$repo" && pwd) || exit 2
  build_abs=$(cd "$repo" && mkdir -p "$build_arg" && cd "$build_arg" && pwd) || exit 2
  # The paths travel on the kernel command line, which splits at spaces.
  case "$repo$build_abs$build_arg" in *[[:space:]]*)
    echo "run.sh: --native-vm cannot pass a path with spaces to the VM ($repo, $build_abs)" >&2; exit 2 ;; esac
fi

# Time limit: boot allowance plus every scenario's own "# timeout:" line.
if [[ -z "$limit" ]]; then
  limit=60
  for s in "${scens[@]}"; do
    t=$(sed -n 's/^# timeout: *\([0-9][0-9]*\).*/\1/p' "$here/scenarios/$s.sh" 2>/dev/null | head -1)
    limit=$((limit + ${t:-60}))
  done
  # The native mode's make reads the Makefiles and checks every object over 9p under TCG first.
  [[ $native == 1 ]] && limit=$((limit + 180))
fi

# copy_with_libs FILE DESTDIR ROOT: FILE into ROOT/DESTDIR, plus its shared libraries at their paths.
copy_with_libs() {
  local f=$1 dest=$2 root=$3
  mkdir -p "$root/$dest"
  cp -L "$f" "$root/$dest/"
  ldd "$f" 2>/dev/null | grep -oE '/[^ ]+\.so[^ ]*' | while read -r lib; do
    mkdir -p "$root/$(dirname "$lib")"
    [[ -e "$root/$lib" ]] || cp -L "$lib" "$root/$lib"
  done
}

# new_root DIR: a fresh initramfs tree with static busybox and the kernel's modules (fetched first).
new_root() {
  "$here/fetch-kernel.sh" "$vmdir/kernel" || exit 1
  local r=$1 bb
  rm -rf "$r"; mkdir -p "$r"/{bin,sbin,usr/bin,usr/sbin,lib/modules,proc,sys,dev,tmp}
  bb=$(command -v busybox || echo /bin/busybox)
  if ldd "$bb" >/dev/null 2>&1; then echo "vcan-vm: $bb is not static (install busybox-static)" >&2; exit 1; fi
  cp "$bb" "$r/bin/busybox"
  ln -s busybox "$r/bin/sh"   # init runs "busybox --install -s" for the other applets
  cp "$vmdir"/kernel/modules/* "$r/lib/modules/"   # the .ko files and their load-order
}

# boot_vm MEM_MB ROOT APPEND [QEMU_ARG]...: packs ROOT, boots it, streams the console into $console
# and the status lines to stdout. Sets rc (qemu's or timeout's exit status) and qsecs.
boot_vm() {
  local mem=$1 root=$2 append=$3; shift 3
  (cd "$root" && find . | cpio -o -H newc --quiet) >"$vmdir/initrd.cpio" || { echo "vcan-vm: cpio failed" >&2; exit 1; }
  # -cpu max: the programs are built for x86-64-v3 (AVX2, FMA), which TCG emulates.
  # 2 vCPUs (multi-threaded TCG) so the controller's threads and the virtual plant can overlap.
  qstart=$(date +%s.%N)
  timeout --kill-after=5 "$limit" qemu-system-x86_64 -m "$mem" -smp 2 -accel tcg,thread=multi -cpu max \
    -nodefaults -display none -no-reboot -serial stdio \
    -kernel "$vmdir/kernel/vmlinuz" -initrd "$vmdir/initrd.cpio" "$@" \
    -append "console=ttyS0 panic=-1 quiet loglevel=1 $append" \
    </dev/null 2>&1 | tr -d '\r' | tee "$console" | grep --line-buffered -E '^(@@|== scenario)' | grep --line-buffered -v '^== scenario .* (limit'
  rc=${PIPESTATUS[0]}
  qsecs=$(awk -v a="$qstart" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')
}

start=$(date +%s.%N)
# The host's 1-minute load average at the start and the end: the VM's CPUs are emulated, so a
# busy host shows up as missed control deadlines inside it; the figure says whether that was so.
read -r load0 _ </proc/loadavg
qsecs=""
vm_status=()   # extra checks the host itself makes
if [[ $host == 1 ]]; then
  # Native run: the same scripts against this machine's vcan0, binaries from the normal build.
  if ! ip link show vcan0 >/dev/null 2>&1; then
    modprobe vcan 2>/dev/null; ip link add dev vcan0 type vcan 2>/dev/null; ip link set vcan0 up 2>/dev/null
  fi
  stage="$vmdir/host-bin"; rm -rf "$stage"; mkdir -p "$stage"
  for b in "${bins[@]}"; do ln -sf "$(cd "$(dirname "$b")" && pwd)/$(basename "$b")" "$stage/"; done
  if ip link show vcan0 >/dev/null 2>&1; then
    echo "@@ host vcan0 PASS $(uname -r): vcan0 is there" | tee "$console"
    BIN="$stage" PATH="$stage:$PATH" "$here/run-scenarios.sh" "$here/scenarios" "$vmdir/host-work" "${scens[@]}" \
      2>&1 | tee -a "$console"
  else
    echo "@@ host vcan0 FAIL no vcan0 on this host (modprobe vcan needs root and a kernel with CONFIG_CAN_VCAN)" | tee "$console"
  fi
  echo "@@END" >>"$console"
  rc=0
elif [[ $native == 1 ]]; then
  # The host's root read-only: nothing in the VM can change this machine outside BUILD_ROOT.
  # multidevs=remap: / spans several file systems, whose inode numbers must not collide in the VM.
  new_root "$vmdir/native-root"
  cp "$here/init-native" "$vmdir/native-root/init"
  # 2 GiB: make and the scenarios' dynamically linked programs, on the host's user space.
  boot_vm 2048 "$vmdir/native-root" \
    "rtdyna_repo=$repo rtdyna_build=$build_abs rtdyna_build_arg=$build_arg rtdyna_scen=$(IFS=,; echo "${scens[*]}")" \
    -virtfs local,path=/,mount_tag=hostroot,security_model=none,readonly=on,multidevs=remap \
    -virtfs "local,path=$build_abs,mount_tag=hostbuild,security_model=none,multidevs=remap"
else
  root="$vmdir/root"
  new_root "$root"
  mkdir -p "$root/opt/rtdyna/bin"
  cp "$here/init" "$root/init"
  cp "$here/lib.sh" "$here/run-scenarios.sh" "$root/opt/rtdyna/"
  cp -r "$here/scenarios" "$here/fixtures" "$root/opt/rtdyna/"
  for b in "${bins[@]}"; do copy_with_libs "$b" opt/rtdyna/bin "$root"; done
  # Debug info is most of the static binaries' size (-g): a smaller initramfs boots faster.
  strip --strip-debug "$root"/opt/rtdyna/bin/* 2>/dev/null || true
  for t in candump cangen cansend; do
    p=$(command -v $t) && copy_with_libs "$p" usr/bin "$root"
  done
  boot_vm 1024 "$root" "rtdyna_scen=$(IFS=,; echo "${scens[*]}")${VCAN_EXPORT:+ rtdyna_export=1}"
  if [[ -n "${VCAN_EXPORT:-}" ]]; then
    rm -rf "$vmdir/work"
    sed -n '/^@@EXPORT-BEGIN/,/^@@EXPORT-END/p' "$console" | grep -v '^@@EXPORT' | base64 -d | tar -xzf - -C "$vmdir" \
      && echo "vcan-vm: the scenarios' work folders are in $vmdir/work"
  fi
fi
secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')
read -r load1 _ </proc/loadavg

# Host-side checks: the run ended by itself within the limit and every scenario ran to its end.
if [[ $host == 0 ]]; then
  vm=vm; [[ $native == 1 ]] && vm=native-vm
  if [[ $rc == 124 || $rc == 137 ]]; then
    vm_status+=("@@ $vm power_off FAIL did not power off within ${limit}s (killed)")
  elif ! grep -q '^@@END' "$console"; then
    vm_status+=("@@ $vm power_off FAIL qemu exited ($rc) before the scenarios finished")
  else
    vm_status+=("@@ $vm power_off PASS powered off after ${secs}s, qemu ${qsecs}s (limit ${limit}s)")
  fi
fi
[[ ${#vm_status[@]} -gt 0 ]] && printf '%s\n' "${vm_status[@]}" >>"$console"

# One result line per scenario; a scenario without any status line counts as one failure.
# result_line NAME LABEL: the line for the status lines "@@ NAME ...", named LABEL.
failed_any=0
result_line() {
  local s=$1 label=$2 p f k note
  p=$(grep -c "^@@ $s [^ ]* PASS" "$console"); f=$(grep -c "^@@ $s [^ ]* FAIL" "$console")
  k=$(grep -c "^@@ $s [^ ]* SKIP" "$console")
  note=""
  if [[ $p == 0 && $f == 0 ]]; then
    if [[ $k -gt 0 ]]; then note=" (skipped: $(grep -m1 "^@@ $s [^ ]* SKIP" "$console" | cut -d' ' -f5-))"
    else f=1; note=" (no status line)"; fi
  elif [[ $k -gt 0 ]]; then
    note=" ($k skipped: $(grep "^@@ $s [^ ]* SKIP" "$console" | cut -d' ' -f3 | tr '\n' ' ' | sed 's/ $//'))"
  fi
  [[ $f -gt 0 ]] && failed_any=1
  echo "$label: $p passed, $f failed$note"
}
{
  for s in $first; do result_line "$s" "vcan-$s"; done
  # The native modes' scenario lines are vcan-host-<name>: they are other checks than the VM's.
  prefix=vcan-; [[ $host == 1 || $native == 1 ]] && prefix=vcan-host-
  for s in "${scens[@]}"; do result_line "$s" "$prefix$s"; done
} >"$out"
[[ ${#vm_status[@]} -gt 0 ]] && printf '%s\n' "${vm_status[@]}"
if [[ $failed_any == 1 ]]; then
  echo "---- console tail ($console) ----"
  # Indented: in the native mode this tail reaches the outer VM's console, which must not count
  # its status lines a second time.
  sed "/^@@EXPORT-BEGIN/,/^@@EXPORT-END/d" "$console" | tail -n 60 | sed 's/^/  | /'
  echo "----"
fi
cat "$out"
mode=VM; [[ $host == 1 ]] && mode=native; [[ $native == 1 ]] && mode="native-in-VM"
echo "vcan: $mode run took ${secs}s${qsecs:+ (qemu start to power-off ${qsecs}s)}, host load ${load0} -> ${load1}"
exit $failed_any
