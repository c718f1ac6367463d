#!/usr/bin/env bash
# A large schemathesis run against the served spec, on SQLite and PostgreSQL:
#   bash bench/schemathesis.sh [EXAMPLES_PER_OPERATION]   (default 200; the suite runs 20)
# It prints the requests sent per operation and fails on any server error or
# answer that does not conform to the spec.
set -euo pipefail
cd "$(dirname "$0")/.."
MANIPCAT_SCHEMATHESIS_EXAMPLES="${1:-200}" python -m pytest -p no:cacheprovider -q -s \
  tests/test_openapi.py -k generated
