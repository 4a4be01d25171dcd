#!/usr/bin/env bash
# ThreadSanitizer on the multi-threaded suites: scripts/sanitize.sh with OCP_SANITIZER=thread.
OCP_SANITIZER=thread exec bash "$(dirname "${BASH_SOURCE[0]}")/sanitize.sh" "$@"
