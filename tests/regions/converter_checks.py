"""The check and run helpers of the converter test drivers (converters_test.py,
baseline_converters_test.py): failures are collected, not raised, so that one run reports them
all."""
import subprocess

failures = []


def check(condition, message):
    """Records a failure unless `condition`; returns it (to skip checks that depend on it)."""
    if not condition:
        failures.append(message)
        print("FAIL:", message)
    return condition


def run(args, expect_ok=True):
    """Runs a program; with `expect_ok`, a non-zero exit is a failure (its output printed)."""
    result = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if expect_ok and result.returncode != 0:
        failures.append(f"{' '.join(args)} exited {result.returncode}: {result.stderr.strip()}")
        print(result.stdout, result.stderr)
    return result
