import sys

try:
    from rungait.cli import main
except KeyboardInterrupt:  # Ctrl-C while the modules load
    sys.exit(130)

main()
