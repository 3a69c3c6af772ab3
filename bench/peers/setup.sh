#!/usr/bin/env bash
# Installs the peer codes of the side-by-side benchmark into a virtual environment
# (default: target/peers/venv; PyPI must be reachable). About 5 minutes: PySPH 1.0b2 has no
# wheel and is compiled here (needs a C compiler); SPlisHSPlasH comes as a manylinux wheel.
set -euo pipefail
cd "$(dirname "$0")/../.."
WORK=${WORK:-target/peers}
mkdir -p "$WORK"
python3 -m venv "$WORK/venv"
PIP="$WORK/venv/bin/pip"
"$PIP" install --upgrade pip
# PySPH's build imports these (and cyarray, a separate package) without build isolation.
"$PIP" install setuptools wheel numpy==2.4.6 Cython==3.3.2 mako==1.4.3 cyarray==1.2 compyle==0.9.1 beaker pytools
"$PIP" install --no-build-isolation pysph==1.0b2
"$PIP" install pysplishsplash==2.19.0
echo "peers installed in $WORK/venv"
