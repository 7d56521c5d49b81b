#!/bin/bash
# lcm-spy's view of a recorded log, headless (LcmSpyCheck.java): the types come from
# lasercam_lcmtypes.jar through CLASSPATH, as the robot guide tells lcm-spy's users to set it.
#   run_spy_check.sh JAVA LCM_JAR JCHART2D_JAR CHECK_JAR TYPES_JAR LASERCAM LOG OUT SKIP_FILE \
#                    REQUIRED_CHANNELS CHANNEL=CLASS...
# OUT gets inspect.json and one PNG per channel (lcm-spy's message view of its first
# message). Exit 77 (ctest SKIP) when SKIP_FILE exists (the log's fixture skipped; "-" for a
# log without one); 1 when
# something needed is missing or a check fails.
set -u
java=$1 lcm_jar=$2 jchart2d_jar=$3 check_jar=$4 types_jar=$5 lasercam=$6 log=$7 out=$8 skip_file=$9
shift 9
if [ "$skip_file" != - ] && [ -e "$skip_file" ]; then
  echo "SKIPPED: the log's fixture skipped: $(cat "$skip_file")"
  exit 77
fi
missing=0
for f in "$java" "$lcm_jar" "$jchart2d_jar" "$check_jar" "$types_jar" "$lasercam" "$log"; do
  [ -e "$f" ] || { echo "FAIL: no $f"; missing=1; }
done
[ -e "$jchart2d_jar" ] || echo "  (jchart2d.jar: Debian's libjchart2d-java, which lcm-spy's message view needs; scripts/setup installs it)"
[ "$missing" = 0 ] || exit 1
rm -rf "$out"
mkdir -p "$out" || exit 1
# Exit status 4: damaged, summarised all the same; the check runs on, then fails.
"$lasercam" inspect "$log" --json > "$out/inspect.json"
inspect_rc=$?
case $inspect_rc in
  0) ;;
  4) echo "FAIL: lasercam inspect says $log is damaged" ;;
  *) echo "FAIL: lasercam inspect $log exited $inspect_rc"; exit 1 ;;
esac
CLASSPATH="$types_jar" "$java" -Djava.awt.headless=true -cp "$lcm_jar:$jchart2d_jar:$check_jar" \
  LcmSpyCheck "$log" "$out/inspect.json" "$out" "$@"
rc=$?
[ "$inspect_rc" = 0 ] || exit 1
exit "$rc"
