#!/usr/bin/env bash
# Make the project runnable on a fresh Debian machine that has only python3 >= 3.11:
# Debian packages open3d and graphviz rendering need, a .venv, and the project
# installed editable with every extra.  Idempotent: the pip step is skipped
# while pyproject.toml (and the interpreter) are unchanged since the last install.
#
# Environment: PYTHON (interpreter for a new venv, default python3),
#              VENV (default .venv), FRIDA_SKIP_APT=1 (never call apt-get).
set -euo pipefail

cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
VENV="${VENV:-.venv}"
STAMP="$VENV/.frida-bootstrap-stamp"
export DEBIAN_FRONTEND=noninteractive PIP_DISABLE_PIP_VERSION_CHECK=1

say() { printf 'bootstrap: %s\n' "$*" >&2; }

apt_updated=0
apt_install() {
    # Install Debian packages when we may; otherwise print the exact command.
    local pkgs=("$@")
    if [[ "${FRIDA_SKIP_APT:-0}" != 1 && "$(id -u)" == 0 ]] && command -v apt-get >/dev/null; then
        if [[ $apt_updated == 0 ]]; then
            apt-get update -qq >/dev/null
            apt_updated=1
        fi
        say "installing Debian packages: ${pkgs[*]}"
        apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null
        return 0
    fi
    say "missing Debian packages; run:  sudo apt-get install -y ${pkgs[*]}"
    return 1
}

have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }

# ---------------------------------------------------------------- system packages
missing=()
have_lib 'libusb-1.0.so.0' || missing+=(libusb-1.0-0)  # open3d's wheel links it
command -v dot >/dev/null || missing+=(graphviz)       # render --format svg|png
if ((${#missing[@]})); then
    apt_install "${missing[@]}" || say "continuing without them: open3d (libusb) or svg/png renders (graphviz) will fail"
fi

# ---------------------------------------------------------------- interpreter and venv
if [[ ! -x "$VENV/bin/python" ]]; then
    "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' || {
        say "$PYTHON is $("$PYTHON" -V 2>&1); frida_bt needs Python >= 3.11"
        exit 1
    }
    if ! "$PYTHON" -c 'import ensurepip, venv' 2>/dev/null; then
        # Debian splits venv/ensurepip out of python3.
        ver="$("$PYTHON" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
        apt_install "python$ver-venv" || { say "cannot create a venv without python$ver-venv"; exit 1; }
    fi
    say "creating $VENV"
    "$PYTHON" -m venv "$VENV"
fi

# ---------------------------------------------------------------- the project
want="$(cat pyproject.toml "$VENV/pyvenv.cfg" | sha256sum | cut -d' ' -f1)"
if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]]; then
    exit 0
fi
say "installing frida-bt[all,dev,cluster] into $VENV (quiet; full log on failure)"
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
if ! "$VENV/bin/python" -m pip install -q -e '.[all,dev,cluster]' >"$log" 2>&1; then
    grep -v 'is ignored' "$log" | tail -n 60 >&2
    say "pip install failed"
    exit 1
fi
echo "$want" >"$STAMP"
say "done"
