#!/usr/bin/env bash
# Create/refresh a project-local virtual environment with pinned versions.
#   tools/venv.sh 313   -> .venv     (Python 3.13: numpy 2.x, bpy 5.3)
#   tools/venv.sh 311   -> .venv311  (Python 3.11: numpy 1.26, bpy 4.5 LTS)
# Idempotent: reinstalls only when requirements/*.txt changed. Downloads are
# cached by pip in ~/.cache/pip (outside the clone).
set -euo pipefail
cd "$(dirname "$0")/.."
tag=${1:?usage: tools/venv.sh 313|311}
case "$tag" in
  313) ver=3.13; dir=.venv ;;
  311) ver=3.11; dir=.venv311 ;;
  *) echo "tools/venv.sh: unknown tag '$tag' (use 313 or 311)" >&2; exit 2 ;;
esac
reqs="requirements/py$tag.txt requirements/bpy$tag.txt"

runs() { "$1" -c 'import sys; sys.exit(0)' >/dev/null 2>&1; }

find_python() {
  # pyenv's installed versions first (its PATH shims may refuse a version that is not
  # selected), then whatever python$ver on PATH actually runs.
  local c r roots=()
  command -v pyenv >/dev/null 2>&1 && roots+=("$(pyenv root)")
  roots+=("$HOME/.pyenv")
  for r in "${roots[@]}"; do
    for c in "$r"/versions/"$ver"*/bin/python"$ver"; do
      [ -x "$c" ] && runs "$c" && { echo "$c"; return; }
    done
  done
  c=$(command -v "python$ver" 2>/dev/null) && runs "$c" && { echo "$c"; return; }
  return 1
}

stamp="$dir/.requirements.sha"
want=$(cat $reqs | sha1sum | cut -d' ' -f1)
if [ -x "$dir/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
py=$(find_python) || { echo "tools/venv.sh: Python $ver not found (PATH or pyenv)" >&2; exit 2; }
echo "== creating $dir with $py"
[ -x "$dir/bin/python" ] || "$py" -m venv "$dir"
"$dir/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
"$dir/bin/python" -m pip install -q --disable-pip-version-check $(printf -- '-r %s ' $reqs)
echo "$want" > "$stamp"
