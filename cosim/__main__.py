import sys

try:
    from cosim.app.cli import main
except KeyboardInterrupt:  # Ctrl-C while the imports load: the same one line as during a run
    print("error: interrupted; no results were written", file=sys.stderr)
    sys.exit(130)

if __name__ == "__main__":
    sys.exit(main())
