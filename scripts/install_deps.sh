#!/usr/bin/env bash
# Installs (as root, with apt-get) exactly the Debian packages merge-bench needs to build, test and
# plot. Idempotent: when everything is present it prints one line and does nothing else.
set -euo pipefail

PACKAGES=(
  cmake g++ make git pkg-config
  libeigen3-dev libyaml-cpp-dev libfcl-dev libccd-dev libpugixml-dev libgeographiclib-dev
  libgtest-dev libgmock-dev libbenchmark-dev libfmt-dev libcli11-dev libspdlog-dev
  libceres-dev libtbb-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev libode-dev
  python3 python3-matplotlib python3-numpy
  python3-dev pybind11-dev python3-pytest   # python/: the merge_bench module and its pytest tests
  slurm-wlm munge   # experiments/slurm/ and its single-node cluster test
  clang-14 libclang-rt-14-dev ninja-build   # scripts/run_hardening.sh: ASan+UBSan and libFuzzer
  clang-format-14   # scripts/check_format.sh: the formatting of changed lines
  # examples/latex/paper.tex (IEEEtran) and its test: pdflatex, booktabs, Times; pdffonts, pdfinfo
  texlive-latex-base texlive-latex-recommended texlive-publishers texlive-fonts-recommended
  poppler-utils
  chromium   # tests/experiments/report_test.cc: the HTML report in headless Chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install_deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
