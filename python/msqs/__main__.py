"""``python -m msqs ARGS``: the same as the ``msqs`` command."""
import subprocess
import sys

from msqs import MsqsError, executable


def main() -> int:
    try:
        program = executable()
    except MsqsError as error:
        print(f"msqs: {error}", file=sys.stderr)
        return 2
    return subprocess.call([str(program), *sys.argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
