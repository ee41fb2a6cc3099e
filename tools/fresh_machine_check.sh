#!/usr/bin/env bash
# The fresh-machine check: runs the README's two commands from nothing in a minimal
# Debian 12 root (debootstrap), in a chroot, and prints what failed and the wall time of each.
#
#   sudo bash tools/fresh_machine_check.sh            both commands: tools/demo.sh, then tools/test.sh
#   sudo bash tools/fresh_machine_check.sh --demo     only `bash tools/demo.sh`
#   sudo bash tools/fresh_machine_check.sh --test     only `bash tools/test.sh`
#   sudo bash tools/fresh_machine_check.sh --load-test  the clean-root load test (below)
#   --keep   leave the root in build/fresh/root.* for inspection (unmounted)
#
# The root: `debootstrap --variant=minbase bookworm` from the Debian mirror that /etc/apt names,
# cached as a tarball under build/fresh/ (each check starts from a fresh copy of it). Into it goes
# what a fresh machine of this kind already has: /etc/resolv.conf, the machine's CA bundle, pip's
# configuration and the PIP_* variables, Debian's git ca-certificates python3 python3-venv
# python3-pip cmake ninja-build g++ (installed once into the cached "dev" tarball), and the host's
# pyenv CPython 3.13 bind-mounted read-only at the same path (PyPI bpy 5.1+ needs Python 3.13,
# which Debian 12 does not have). The committed HEAD of this checkout (not the work tree) is cloned
# to /work/brdfmix with /work/shared (the repository's ../shared) beside it, bind-mounted read-only.
#
# The clean-root load test (--load-test): a root WITHOUT any -dev package and without Debian's
# Blender (python3, python3-venv, python3-pip and the X/GL runtime libraries PyPI's bpy links), in
# which PyPI bpy 4.5 (Debian's Python 3.11) and bpy 5.2 (the pyenv 3.13) install the extension zip
# of `bash tools/build_addon.sh` (built on the host) the way Blender installs an extension,
# enable it, create a material headless through brdfmix.blender.api on the built-in database,
# render it in Cycles and check the picture is not flat (tools/clean_root_load_test.py).
#
# Needs root (debootstrap, chroot, mounts). Not part of .ci/run: a full run takes about an hour.
# Logs: build/fresh/logs/. Exit status 1 if any command failed.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The commit checked, fixed at the start: HEAD may move while a check of an hour runs.
REV="$(git -C "$HERE" rev-parse HEAD)"
CACHE="$HERE/build/fresh"
LOGS="$CACHE/logs"
SHARED="$(cd "$HERE/.." && pwd)/shared"
[ -d "$SHARED" ] || SHARED=/work/shared
PY313="${BRDFMIX_PY313:-$(ls -d "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.13* 2>/dev/null | sort -V | tail -1)}"
MIRROR="$(sed -n 's/^URIs: *\(http[^ ]*debian\)\/\?$/\1/p' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1)"
MIRROR="${MIRROR:-http://deb.debian.org/debian}"
DEV_PACKAGES="git ca-certificates python3 python3-venv python3-pip cmake ninja-build g++"
# What PyPI's bpy links at run time (no -dev package): found by `ldd bpy/__init__.so` in the root.
CLEAN_PACKAGES="ca-certificates python3 python3-venv python3-pip libx11-6 libxrender1 libxxf86vm1 libxfixes3
  libxi6 libxkbcommon0 libsm6 libice6 libgl1 libegl1 libwayland-client0 libwayland-cursor0 libwayland-egl1
  libxcursor1 libxinerama1 libxrandr2 libdbus-1-3 libgomp1"

run_demo=1 run_test=1 run_load=0 keep=0
for arg in "$@"; do
  case "$arg" in
    --demo) run_demo=1 run_test=0 ;;
    --test) run_demo=0 run_test=1 ;;
    --load-test) run_demo=0 run_test=0 run_load=1 ;;
    --keep) keep=1 ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) echo "fresh_machine_check: unknown option '$arg' (see --help)" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "fresh_machine_check: needs root (debootstrap, chroot, mounts); run it with sudo" >&2; exit 2; }
if ! command -v debootstrap >/dev/null 2>&1; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends debootstrap >/dev/null
fi
mkdir -p "$CACHE" "$LOGS"

ROOT=""
MOUNTS=()
cleanup() {
  local i
  for ((i = ${#MOUNTS[@]} - 1; i >= 0; i--)); do
    umount -R "${MOUNTS[$i]}" 2>/dev/null || umount -l -R "${MOUNTS[$i]}" 2>/dev/null || true
  done
  MOUNTS=()
  if [ -n "$ROOT" ] && [ -d "$ROOT" ]; then
    if findmnt -rn -o TARGET | grep -q "^$ROOT/"; then
      echo "fresh_machine_check: something is still mounted under $ROOT; not deleting it" >&2
    elif [ "$keep" = 1 ]; then
      echo "fresh_machine_check: root kept at $ROOT" >&2
    else
      rm -rf "$ROOT"
    fi
  fi
  ROOT=""
}
trap cleanup EXIT
trap 'exit 130' INT TERM

bind() {  # bind SRC DST [ro]
  mkdir -p "$2"
  mount --bind "$1" "$2"
  MOUNTS+=("$2")
  [ "${3:-}" = ro ] && mount -o remount,bind,ro "$2"
  return 0
}

# The cached roots: base (debootstrap minbase) -> dev / clean (base + Debian packages).
TAR=""
base_tarball() {  # -> TAR
  local tar="$CACHE/bookworm-minbase.tar"
  if [ ! -f "$tar" ]; then
    local tmp="$CACHE/minbase.tmp"
    rm -rf "$tmp"
    echo "fresh_machine_check: debootstrap --variant=minbase bookworm ($MIRROR), once" >&2
    debootstrap --variant=minbase bookworm "$tmp" "$MIRROR" >"$LOGS/debootstrap.log" 2>&1 \
      || { tail -20 "$LOGS/debootstrap.log" >&2; exit 1; }
    tar -C "$tmp" -cf "$tar.part" . && mv "$tar.part" "$tar"
    rm -rf "$tmp"
  fi
  TAR="$tar"
}

new_root() {  # new_root TARBALL -> sets ROOT to a fresh copy, mounted, machine files copied in
  ROOT="$(mktemp -d "$CACHE/root.XXXXXX")"
  tar -C "$ROOT" -xf "$1"
  cp /etc/resolv.conf "$ROOT/etc/resolv.conf"
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then   # the machine's apt sources (updates, security)
    cp /etc/apt/sources.list.d/debian.sources "$ROOT/etc/apt/sources.list.d/"
    : >"$ROOT/etc/apt/sources.list"
  fi
  mount -t proc proc "$ROOT/proc"; MOUNTS+=("$ROOT/proc")
  mount -t sysfs sys "$ROOT/sys"; MOUNTS+=("$ROOT/sys")
  mkdir -p "$ROOT/dev"; mount --rbind /dev "$ROOT/dev"; mount --make-rslave "$ROOT/dev"; MOUNTS+=("$ROOT/dev")
}

machine_files() {  # what a machine of this kind has besides packages: CA bundle, pip configuration, Python 3.13
  mkdir -p "$ROOT/etc/ssl/certs" "$ROOT/etc/xdg"
  cp /etc/ssl/certs/ca-certificates.crt "$ROOT/etc/ssl/certs/ca-certificates.crt"
  [ -f /etc/pip.conf ] && cp /etc/pip.conf "$ROOT/etc/pip.conf"
  [ -d /etc/xdg/pip ] && cp -r /etc/xdg/pip "$ROOT/etc/xdg/"
  if [ -n "$PY313" ] && [ -x "$PY313/bin/python3.13" ]; then
    bind "$PY313" "$ROOT$PY313" ro
  else
    echo "fresh_machine_check: no pyenv CPython 3.13 on this machine (PyPI bpy 5.2 will be missing)" >&2
  fi
}

in_root() {  # in_root LOG COMMAND...: runs a shell command in the chroot with a fresh machine's environment
  local log="$1"; shift
  local env=(HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8
             TERM=dumb DEBIAN_FRONTEND=noninteractive)
  local v
  for v in $(compgen -e | grep -E '^(PIP_|SSL_CERT_|REQUESTS_CA_BUNDLE$|CURL_CA_BUNDLE$|GIT_SSL_CAINFO$)'); do
    env+=("$v=${!v}")
  done
  chroot "$ROOT" /usr/bin/env -i "${env[@]}" /bin/bash -c "$*" >"$log" 2>&1
}

packaged_tarball() {  # packaged_tarball NAME PACKAGES -> TAR, a cached tarball of base + packages
  local tar="$CACHE/bookworm-$1.tar"
  if [ ! -f "$tar" ]; then
    echo "fresh_machine_check: the '$1' root: base + $2 (apt-get, once)" >&2
    base_tarball
    new_root "$TAR"
    in_root "$LOGS/root-$1.log" "apt-get update -qq && apt-get install -y -qq --no-install-recommends $(echo $2) && apt-get clean" \
      || { tail -20 "$LOGS/root-$1.log" >&2; exit 1; }
    local i
    for ((i = ${#MOUNTS[@]} - 1; i >= 0; i--)); do umount -R "${MOUNTS[$i]}"; done
    MOUNTS=()
    tar -C "$ROOT" -cf "$tar.part" . && mv "$tar.part" "$tar"
    rm -rf "$ROOT"; ROOT=""
  fi
  TAR="$tar"
}

clock() { date +%s; }
fmt() { printf '%d min %02d s' $(($1 / 60)) $(($1 % 60)); }
RESULTS=()
status=0
step() {  # step NAME LOG COMMAND...
  local name="$1" log="$2"; shift 2
  local t0 rc=0
  t0=$(clock)
  echo "fresh_machine_check: $name ... (log: $log)" >&2
  in_root "$log" "$@" || rc=$?
  local dt=$(($(clock) - t0))
  if [ $rc -eq 0 ]; then
    RESULTS+=("$name: OK, wall $(fmt $dt)")
  else
    status=1
    RESULTS+=("$name: FAILED (exit $rc), wall $(fmt $dt); log $log")
    echo "---- $name failed; the end of its log:" >&2
    grep -E "FAILED|ERROR|Error|error:|failed" "$log" | tail -30 >&2 || true
    tail -15 "$log" >&2
    echo "----" >&2
  fi
  return 0
}

report() {
  echo "== fresh_machine_check (${REV:0:7}, $(date -u '+%Y-%m-%d %H:%M UTC'))"
  printf '%s\n' "${RESULTS[@]}"
  [ $status -eq 0 ] && echo "== all passed" || echo "== FAILED (see above)"
}

if [ $run_demo = 1 ] || [ $run_test = 1 ]; then
  packaged_tarball dev "$DEV_PACKAGES"
  new_root "$TAR"
  machine_files
  mkdir -p "$ROOT/work"
  git clone -q --no-checkout "$HERE" "$ROOT/work/brdfmix"
  git -C "$ROOT/work/brdfmix" checkout -q --detach "$REV"
  bind "$SHARED" "$ROOT/work/shared" ro
  stamp="$(date -u +%Y%m%d-%H%M%S)"
  [ $run_demo = 1 ] && step "bash tools/demo.sh" "$LOGS/demo-$stamp.log" "cd /work/brdfmix && bash tools/demo.sh"
  [ $run_test = 1 ] && step "bash tools/test.sh" "$LOGS/test-$stamp.log" "cd /work/brdfmix && bash tools/test.sh"
  cleanup
fi

if [ $run_load = 1 ]; then
  # The extension zip is built on the host, from this checkout, the documented way.
  step_host_log="$LOGS/build_addon.log"
  echo "fresh_machine_check: bash tools/build_addon.sh (host) ... (log: $step_host_log)" >&2
  (cd "$HERE" && bash tools/build_addon.sh) >"$step_host_log" 2>&1 || { tail -20 "$step_host_log" >&2; exit 1; }
  zip="$(ls -t "$HERE"/build/addon/brdfmix-*-linux_x64.zip 2>/dev/null | head -1)"
  [ -n "$zip" ] || { echo "fresh_machine_check: build_addon.sh wrote no extension zip" >&2; exit 1; }
  packaged_tarball clean "$CLEAN_PACKAGES"
  for v in ${BRDFMIX_LOAD_BPY:-4.5 5.2}; do
    new_root "$TAR"
    machine_files
    devs="$(chroot "$ROOT" dpkg-query -W -f '${Package}\n' | grep -E -- '-dev(:|$)|^blender$' || true)"
    if [ -n "$devs" ]; then echo "fresh_machine_check: the clean root has $devs" >&2; exit 1; fi
    mkdir -p "$ROOT/work"
    cp "$zip" "$ROOT/work/"
    cp "$HERE/tools/clean_root_load_test.py" "$ROOT/work/"
    python="/usr/bin/python3"
    if [ "${v%%.*}" -ge 5 ] && [ "${v#*.}" -ge 1 ]; then python="$PY313/bin/python3.13"; fi
    step "clean root: PyPI bpy $v ($python): install the extension, enable, render" \
      "$LOGS/load-bpy-$v.log" \
      "set -e; $python -m venv /opt/bpy && /opt/bpy/bin/python -m pip install -q 'bpy==$v.*' && \
       cd /work && /opt/bpy/bin/python clean_root_load_test.py /work/$(basename "$zip") /work/out-$v"
    mkdir -p "$CACHE/load-out"
    cp -r "$ROOT/work/out-$v" "$CACHE/load-out/" 2>/dev/null || true
    grep '^load-test:' "$LOGS/load-bpy-$v.log" >&2 || true
    cleanup
  done
fi
report
exit $status
