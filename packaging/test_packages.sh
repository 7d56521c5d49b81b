#!/bin/sh
# The Debian packages of a built tree, end to end:
#  1. cpack builds them (BUILD_DIR/CPackConfig.cmake, output in OUT_DIR/debs);
#  2. lintian reports no error and no warning;
#  3. their Depends are installed packages of this machine (dpkg-shlibdeps found them) and
#     cover the package of every library the programs link directly;
#  4. dpkg installs them into a scratch root (OUT_DIR/root; maintainer scripts run outside a
#     chroot with DPKG_ROOT set, so postinst's sysusers and tmpfiles work on that root): the
#     files are in place under /usr, the configuration is a conffile, the user lasercam and
#     /var/lib/lasercam exist, no unit is enabled, `systemd-analyze verify --root` passes on
#     the installed units, and the installed programs run;
#  5. a reinstall keeps an edited conffile; removal keeps the conffile; purge removes the
#     conffile, /etc/lasercam, /var/lib/lasercam and the links of `systemctl enable`, keeps
#     a recorded log, and leaves nothing else of the packages.
#   test_packages.sh BUILD_DIR OUT_DIR COMPONENT...     (components: lasercamd, lasercam)
# Needs root (the postinst creates a user and chowns folders in the scratch root) and
# cpack, dpkg, lintian, systemd-analyze, systemctl; SKIPPED (77) without them.
set -eu
build=$1 out=$2
shift 2
components="$*"

[ "$(id -u)" -eq 0 ] || { echo "SKIPPED: needs root (dpkg --root with maintainer scripts)"; exit 77; }
for tool in cpack dpkg dpkg-deb dpkg-query lintian systemd-analyze systemctl objdump; do
  command -v "$tool" >/dev/null 2>&1 || { echo "SKIPPED: no $tool (scripts/setup installs it)"; exit 77; }
done

fail() { echo "FAIL: $*"; exit 1; }
has() { case " $components " in *" $1 "*) return 0 ;; *) return 1 ;; esac; }

rm -rf "$out"
mkdir -p "$out/debs"
start=$(date +%s)

# 1. Build.
cpack --config "$build/CPackConfig.cmake" -B "$out/debs" > "$out/cpack.log" 2>&1 ||
  { cat "$out/cpack.log"; fail "cpack failed"; }
rm -rf "$out/debs/_CPack_Packages"
debs=""
version=$(sed -n 's/^set(CPACK_PACKAGE_VERSION "\(.*\)")$/\1/p' "$build/CPackConfig.cmake")
[ -n "$version" ] || fail "no CPACK_PACKAGE_VERSION in $build/CPackConfig.cmake"
for c in $components; do
  deb="$out/debs/${c}_${version}_$(dpkg --print-architecture).deb"
  [ -f "$deb" ] || { ls -l "$out/debs"; fail "cpack made no $deb"; }
  [ "$(dpkg-deb -f "$deb" Package)" = "$c" ] || fail "$deb: Package is not $c"
  if dpkg-deb -c "$deb" | grep -q '\./usr/local/'; then
    fail "$deb installs into /usr/local"
  fi
  debs="$debs $deb"
done
echo "built:$(for d in $debs; do printf ' %s (%s bytes)' "$(basename "$d")" "$(stat -c %s "$d")"; done)"

# 2. lintian: no error and no warning (its informational tags are neither shown nor failed on).
# shellcheck disable=SC2086
if ! lintian --fail-on error,warning --tag-display-limit 0 $debs > "$out/lintian.txt" 2>&1; then
  cat "$out/lintian.txt"
  fail "lintian reports errors or warnings"
fi
echo "lintian: $(grep -c '^[EWI]:' "$out/lintian.txt" || true) tags, none an error or warning"

# 3. Depends: each relation has an alternative installed here (at a version that satisfies
# it), and the package of every directly linked library is among them.
satisfied() {  # "name" or "name (op version)": status 0 when installed here and satisfying it
  name=$(echo "$1" | sed 's/(.*//; s/ //g')
  have=$(dpkg-query -W -f='${db:Status-Abbrev} ${Version}' "$name" 2>/dev/null) || return 1
  case "$have" in ii*) ;; *) return 1 ;; esac
  rel=$(echo "$1" | sed -n 's/.*(\(.*\)).*/\1/p')
  [ -z "$rel" ] && return 0
  # shellcheck disable=SC2086
  dpkg --compare-versions "${have#ii? }" $rel
}
owner_of() {  # a library's file -> the package that ships it (dpkg knows /lib or /usr/lib)
  for p in "$1" "$(readlink -f "$1")"; do
    for q in "$p" "${p#/usr}" "/usr$p"; do
      o=$(dpkg-query -S "$q" 2>/dev/null | head -n 1 | cut -d: -f1)
      [ -n "$o" ] && { echo "$o"; return 0; }
    done
  done
  return 1
}
arch=$(dpkg --print-architecture)
for deb in $debs; do
  dpkg-deb -f "$deb" Depends | tr ',' '\n' > "$out/relations"
  while read -r relation; do
    [ -n "$relation" ] || continue
    echo "$relation" | tr '|' '\n' > "$out/alternatives"
    ok=no
    while read -r alt; do
      if satisfied "$alt"; then ok=yes; break; fi
    done < "$out/alternatives"
    [ "$ok" = yes ] || fail "$(basename "$deb"): Depends '$relation' is not installed here"
  done < "$out/relations"
done
mkdir -p "$out/x"
for deb in $debs; do
  dpkg-deb -x "$deb" "$out/x"
done
for bin in usr/sbin/lasercamd:lasercamd usr/bin/lasercam:lasercam usr/bin/lasercam-sim:lasercam; do
  pkg=${bin#*:} bin=${bin%:*}
  has "$pkg" || continue
  [ -f "$out/x/$bin" ] || fail "$pkg has no /$bin"
  dpkg-deb -f "$out/debs/${pkg}_${version}_$arch.deb" Depends | tr ',|' '\n\n' | sed 's/(.*//; s/ //g' \
    > "$out/names"
  for lib in $(objdump -p "$out/x/$bin" | awk '$1 == "NEEDED" { print $2 }'); do
    # ldd: "libx.so.1 => /path (addr)", or "/path/ld-linux...so.2 (addr)" for the loader.
    path=$(ldd "$out/x/$bin" | awk -v l="$lib" '$1 == l && $2 == "=>" { print $3; exit }
                                              { n = split($1, p, "/") } n > 1 && p[n] == l { print $1; exit }')
    [ -f "$path" ] || fail "/$bin links $lib, which the dynamic loader does not find here"
    owner=$(owner_of "$path") || fail "/$bin links $path, which no package owns"
    grep -qxF "$owner" "$out/names" ||
      fail "/$bin links $lib of package $owner, but the Depends of $pkg lack it"
  done
done
rm -rf "$out/x" "$out/relations" "$out/alternatives" "$out/names"
echo "depends: installed here, and they hold the package of every directly linked library"

# 4. Install into a scratch root.
root="$out/root"
mkdir -p "$root/var/lib/dpkg/info" "$root/var/lib/dpkg/updates" "$root/var/lib/dpkg/triggers"
: > "$root/var/lib/dpkg/status"
dpkg_root() {
  dpkg --root="$root" --force-depends --force-script-chrootless --log="$out/dpkg.log" "$@" \
    >> "$out/dpkg.out" 2>&1 || { cat "$out/dpkg.out"; fail "dpkg $*"; }
}
status() { dpkg-query --root="$root" -W -f='${db:Status-Abbrev}' "$1" 2>/dev/null || true; }
# shellcheck disable=SC2086
dpkg_root -i $debs
for c in $components; do
  [ "$(status "$c")" = "ii " ] || fail "$c is not installed in the scratch root: '$(status "$c")'"
done

if has lasercamd; then
  for f in usr/sbin/lasercamd usr/libexec/lasercam/lasercam-logger-run; do
    [ -x "$root/$f" ] || fail "/$f is not installed or not executable"
  done
  for f in usr/lib/systemd/system/lasercamd.service usr/lib/systemd/system/lasercam-logger.service \
           usr/lib/sysusers.d/lasercam.conf usr/lib/tmpfiles.d/lasercam.conf etc/lasercam/lasercamd.toml \
           usr/share/doc/lasercamd/copyright usr/share/doc/lasercamd/changelog.gz \
           usr/share/doc/lasercamd/lasercamd.example.toml usr/share/man/man8/lasercamd.8.gz; do
    [ -f "$root/$f" ] || fail "/$f is not installed"
  done
  grep -qx 'ExecStart=/usr/sbin/lasercamd --config /etc/lasercam/lasercamd.toml' \
    "$root/usr/lib/systemd/system/lasercamd.service" || fail "lasercamd.service's ExecStart is not /usr/sbin/lasercamd --config /etc/lasercam/lasercamd.toml"
  grep -qx 'ExecStart=/usr/libexec/lasercam/lasercam-logger-run' \
    "$root/usr/lib/systemd/system/lasercam-logger.service" || fail "lasercam-logger.service's ExecStart is not /usr/libexec/lasercam/lasercam-logger-run"
  dpkg-query --root="$root" -W -f='${Conffiles}\n' lasercamd | grep -q '^ /etc/lasercam/lasercamd.toml [0-9a-f]\{32\}$' ||
    fail "/etc/lasercam/lasercamd.toml is not a conffile of lasercamd"
  # What the postinst made: the user (sysusers) and the folders (tmpfiles), owned by it.
  uid=$(awk -F: '$1 == "lasercam" { print $3 }' "$root/etc/passwd" 2>/dev/null)
  [ -n "$uid" ] || fail "postinst did not create the user lasercam (no entry in the root's /etc/passwd)"
  for group in dialout video; do
    awk -F: -v g="$group" '$1 == g { print $4 }' "$root/etc/group" | tr ',' '\n' | grep -qx lasercam ||
      fail "the user lasercam is not in the group $group"
  done
  for d in var/lib/lasercam var/lib/lasercam/logs; do
    [ "$(stat -c '%u %a' "$root/$d" 2>/dev/null)" = "$uid 750" ] ||
      fail "/$d is not a folder of uid $uid with mode 750: $(stat -c '%u %a' "$root/$d" 2>&1)"
  done
  # Nothing enabled.
  for unit in lasercamd.service lasercam-logger.service; do
    state=$(systemctl --root="$root" is-enabled "$unit" 2>&1 || true)
    [ "$state" = disabled ] || fail "$unit is '$state' after install, not disabled"
  done
  # systemd-analyze verify on the installed units inside the root: it also checks that their
  # executables are there. The root has no systemd of its own: the host's units (targets,
  # slices) are lent to it in /run for the check, and taken back.
  mkdir -p "$root/run/systemd/system"
  cp -a /usr/lib/systemd/system/. "$root/run/systemd/system/"
  systemd-analyze verify --root="$root" lasercamd.service lasercam-logger.service > "$out/verify.txt" 2>&1 ||
    { cat "$out/verify.txt"; fail "systemd-analyze verify of the installed units"; }
  rm -rf "$root/run"
  # The installed programs run.
  "$root/usr/sbin/lasercamd" --help | grep -q '^usage: lasercamd' || fail "installed lasercamd --help"
  "$root/usr/sbin/lasercamd" --check-config "$root/etc/lasercam/lasercamd.toml" > /dev/null ||
    fail "installed lasercamd rejects the installed /etc/lasercam/lasercamd.toml"
  mkdir -p "$out/logs"
  "$root/usr/libexec/lasercam/lasercam-logger-run" --prune "$out/logs" 0 || fail "installed lasercam-logger-run --prune"
  echo "lasercamd: files, conffile, user uid $uid, folders, units verified and disabled, programs run"
fi

if has lasercam; then
  for f in usr/bin/lasercam usr/bin/lasercam-sim; do
    [ -x "$root/$f" ] || fail "/$f is not installed or not executable"
  done
  for f in usr/share/lasercam/lasercamd-sim.toml usr/share/lasercam/scenes/robot.toml \
           usr/share/lasercam/scenes/calibration-room.toml usr/share/doc/lasercam/copyright \
           usr/share/doc/lasercam/changelog.gz usr/share/man/man1/lasercam.1.gz \
           usr/share/man/man1/lasercam-sim.1.gz; do
    [ -f "$root/$f" ] || fail "/$f is not installed"
  done
  [ "$("$root/usr/bin/lasercam" --version)" = "lasercam $version" ] ||
    fail "installed lasercam --version is '$("$root/usr/bin/lasercam" --version)', not 'lasercam $version'"
  "$root/usr/bin/lasercam" --help | grep -q 'calibrate' || fail "installed lasercam --help"
  # An installed scene renders with the installed simulator (the rig it includes is there).
  "$root/usr/bin/lasercam-sim" render --scene "$root/usr/share/lasercam/scenes/chessboard.toml" \
    --out "$out/frames" --pose 0 --tilt 0 > /dev/null || fail "installed lasercam-sim render of an installed scene"
  [ -s "$out/frames/pose000_tilt+000.0.png" ] || fail "lasercam-sim render wrote no pose000_tilt+000.0.png"
  if has lasercamd; then
    "$root/usr/sbin/lasercamd" --check-config "$root/usr/share/lasercam/lasercamd-sim.toml" > /dev/null ||
      fail "installed lasercamd rejects /usr/share/lasercam/lasercamd-sim.toml"
  fi
  echo "lasercam: files run (version $version, a scene renders)"
fi

# 5. Reinstall, remove, purge.
if has lasercamd; then
  cfg="$root/etc/lasercam/lasercamd.toml"
  echo "# edited by the packaging test" >> "$cfg"
  # shellcheck disable=SC2086
  dpkg_root -i $debs
  tail -n 1 "$cfg" | grep -qx '# edited by the packaging test' || fail "a reinstall replaced the edited conffile"
  # What the admin and the logger add, that purge must handle.
  systemctl --root="$root" enable lasercamd.service lasercam-logger.service > /dev/null 2>&1 ||
    fail "systemctl --root enable"
  [ -L "$root/etc/systemd/system/multi-user.target.wants/lasercamd.service" ] || fail "systemctl enable made no link"
  : > "$root/etc/lasercam/logger.env"
  echo log > "$root/var/lib/lasercam/logs/lasercam-20260101-000000.lcmlog"
  : > "$root/var/lib/lasercam/logs/stray.tmp"
fi
# shellcheck disable=SC2086
dpkg_root -r $components
for c in $components; do
  got=$(status "$c")
  if [ "$c" = lasercamd ]; then
    [ "$got" = "rc " ] || fail "lasercamd after removal: '$got', not 'rc ' (removed, conffile kept)"
  else
    # Without conffiles a package is gone at removal: "un" or not known at all.
    [ -z "$got" ] || [ "$got" = "un " ] || fail "$c after removal: '$got', not gone"
  fi
done
if has lasercamd; then
  [ ! -e "$root/usr/sbin/lasercamd" ] || fail "removal left /usr/sbin/lasercamd"
  [ -f "$root/etc/lasercam/lasercamd.toml" ] || fail "removal (not purge) deleted the conffile"
fi
# shellcheck disable=SC2086
dpkg_root -P $components
for c in $components; do
  got=$(status "$c")
  [ -z "$got" ] || [ "$got" = "un " ] || fail "$c after purge: '$got'"
done
if has lasercamd; then
  grep -q 'purge kept the recorded logs' "$out/dpkg.out" || fail "purge did not say that it kept the logs"
  [ -f "$root/var/lib/lasercam/logs/lasercam-20260101-000000.lcmlog" ] || fail "purge deleted a recorded log"
  rm -r "$root/var/lib/lasercam"
fi
# Left: dpkg's own database and log, the user and groups of sysusers (Debian keeps system
# users), and the empty folder systemctl enable made. Anything else is a leftover.
left=$(cd "$root" && find . -mindepth 1 \
  ! -path './var' ! -path './var/lib' ! -path './var/lib/dpkg' ! -path './var/lib/dpkg/*' \
  ! -path './etc' ! -regex '\./etc/\(passwd\|group\|shadow\|gshadow\)-?' ! -path './etc/.pwd.lock' \
  ! -path './etc/systemd' ! -path './etc/systemd/system' ! -path './etc/systemd/system/multi-user.target.wants' \
  -print)
[ -z "$left" ] || fail "purge left: $left"
if has lasercamd; then
  [ -z "$(ls -A "$root/etc/systemd/system/multi-user.target.wants")" ] || fail "purge left links of systemctl enable"
fi
echo "remove and purge: clean ($(( $(date +%s) - start )) s in all)"
echo "packaging: OK"
