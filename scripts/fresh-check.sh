#!/usr/bin/env bash
# fresh-check.sh: proves the README's two commands on a clean Debian 12.
#
#   sudo bash scripts/fresh-check.sh [--readme] [--keep] [--root DIR] [--mirror URL]
#
# Builds a minbase bookworm root with debootstrap (from Debian's packages,
# nothing else), clones this repository's committed tree into it (git clone:
# no build folders, no node_modules, nothing uncommitted), and runs inside
# it, as root, with no standard input and CI=true:
#
#   1. bash .ci/run          (scripts/test.sh: setup, build, every test)
#   2. bash scripts/demo.sh  (the README's main job)
#
# printing the time of each and PASS or FAIL. Exit 0 only when both pass.
# --readme: the README's two commands exactly as a user types them (no
# CI=true): `bash scripts/demo.sh`, then `bash scripts/test.sh` (setup, the
# build, every test once; a missing optional tool would be a skip, which the
# summary counts). About half the time: no sanitizer pass, no fuzzing.
# Too slow for every CI run (about 30 to 60 minutes on 2 cores, most of it
# apt-get and the two test passes); run it before a change to setup.sh,
# the CMake files or the npm pins lands. The root is made afresh and removed
# at the end; with --keep it stays, and a later --keep run reuses it (skips
# debootstrap, copies the tree afresh: quicker, but no longer a clean root,
# and it says so).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
root=/var/tmp/radm-fresh-root
mirror=http://deb.debian.org/debian
keep=0
readme=0
while [ $# -gt 0 ]; do
  case $1 in
  --readme) readme=1; shift ;;
  --keep) keep=1; shift ;;
  --root) root=$2; shift 2 ;;
  --mirror) mirror=$2; shift 2 ;;
  -h|--help) sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
  *) echo "fresh-check: unknown option $1 (try --help)" >&2; exit 2 ;;
  esac
done
if [ "$(id -u)" -ne 0 ]; then
  echo "fresh-check: needs root (debootstrap, chroot, mounts): sudo bash $0" >&2
  exit 2
fi
if ! command -v debootstrap >/dev/null 2>&1; then
  echo "fresh-check: installing debootstrap" >&2
  DEBIAN_FRONTEND=noninteractive apt-get update -q </dev/null >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends debootstrap </dev/null >&2
fi

mounted=()
cleanup() {
  local m
  for ((i = ${#mounted[@]} - 1; i >= 0; i--)); do
    m=${mounted[$i]}
    umount -l "$m" 2>/dev/null || true
  done
  if [ "$keep" -eq 0 ] && [ -d "$root" ]; then
    rm -rf --one-file-system "$root"
  fi
}
trap cleanup EXIT

now() { date +%s; }
t0=$(now)
clean=1
if [ "$keep" -eq 1 ] && [ -x "$root/usr/bin/apt-get" ]; then
  clean=0
  echo "fresh-check: reusing $root (--keep): NOT a clean root" >&2
else
  rm -rf --one-file-system "$root"
  mkdir -p "$root"
  echo "fresh-check: debootstrap --variant=minbase bookworm $root" >&2
  debootstrap --variant=minbase bookworm "$root" "$mirror" </dev/null >"$root.debootstrap.log" 2>&1 || {
    tail -20 "$root.debootstrap.log" >&2
    echo "fresh-check: debootstrap failed (log: $root.debootstrap.log)" >&2
    exit 1
  }
fi
# A Debian 12 install's usual sources: the release, its updates, security.
cat >"$root/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
cp /etc/resolv.conf "$root/etc/resolv.conf"
# The network's own TLS trust (a proxy that re-signs https, as on the
# development and CI machines): its extra CA certificates go into the root,
# where Debian's ca-certificates (installed by setup.sh) picks them up. They
# belong to the network, not to the project; nothing else is carried over.
if ls /usr/local/share/ca-certificates/*.crt >/dev/null 2>&1; then
  mkdir -p "$root/usr/local/share/ca-certificates"
  cp /usr/local/share/ca-certificates/*.crt "$root/usr/local/share/ca-certificates/"
fi
for m in proc sys dev dev/pts; do
  mkdir -p "$root/$m"
  case $m in
  proc) mount -t proc proc "$root/proc" ;;
  sys) mount -t sysfs sys "$root/sys" ;;
  dev) mount --bind /dev "$root/dev" ;;
  dev/pts) mount --bind /dev/pts "$root/dev/pts" ;;
  esac
  mounted+=("$root/$m")
done
t_root=$(( $(now) - t0 ))

# A clone of the committed tree (with its .git: the format check and the
# version read it), as a user's `git clone` gives it; what is not committed
# is not in it.
rm -rf "$root/src"
mkdir -p "$root/src"
if git -C "$here" rev-parse --git-dir >/dev/null 2>&1; then
  if [ -n "$(git -C "$here" status --porcelain --untracked-files=normal)" ]; then
    echo "fresh-check: note: uncommitted changes in $here are not in the clone" >&2
  fi
  git clone -q --no-hardlinks "$here" "$root/src/radm"
else
  mkdir -p "$root/src/radm"
  tar -C "$here" --exclude=./build --exclude=./build-asan --exclude=./tools/node/node_modules \
      -cf - . | tar -C "$root/src/radm" -xf -
fi
echo "fresh-check: tree copied ($(du -sh "$root/src/radm" | cut -f1)) into $root/src/radm" >&2

# Runs one command inside the root with a clean environment and no stdin.
extra_env=()
[ -n "${NODE_EXTRA_CA_CERTS:-}" ] && extra_env+=("NODE_EXTRA_CA_CERTS=$NODE_EXTRA_CA_CERTS")
ci_env=CI=true
[ "$readme" -eq 1 ] && ci_env=CI=
inside() {
  chroot "$root" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM=dumb "$ci_env" "${extra_env[@]}" \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    /bin/bash -c "cd /src/radm && $1" </dev/null
}

status=0
step() {
  local name=$1 cmd=$2 log t s rc
  log="$root.$name.log"
  t=$(now)
  echo "fresh-check: $name: $cmd (log: $log)" >&2
  set +e
  inside "$cmd" >"$log" 2>&1
  rc=$?
  set -e
  s=$(( $(now) - t ))
  if [ $rc -eq 0 ]; then
    printf 'fresh-check: %-10s PASS in %d s\n' "$name" "$s"
  else
    tail -40 "$log" >&2
    printf 'fresh-check: %-10s FAIL (exit %d) in %d s; log: %s\n' "$name" "$rc" "$s" "$log"
    status=1
  fi
}
if [ "$clean" -eq 1 ]; then
  printf 'fresh-check: clean bookworm minbase root made in %d s\n' "$t_root"
else
  printf 'fresh-check: reused root (not clean) ready in %d s\n' "$t_root"
fi
if [ "$readme" -eq 1 ]; then
  step demo "bash scripts/demo.sh"
  step test "bash scripts/test.sh"
  skipped=$(grep -c "\*\*\*Skipped\|Not Run" "$root.test.log" || true)
  printf 'fresh-check: tests skipped or not run: %s\n' "$skipped"
else
  step ci "bash .ci/run"
  step demo "bash scripts/demo.sh"
fi
printf 'fresh-check: total %d s\n' "$(( $(now) - t0 ))"
exit $status
