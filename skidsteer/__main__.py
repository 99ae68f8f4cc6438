import sys

try:
    from skidsteer.cli import main
except KeyboardInterrupt:  # Ctrl-C while the libraries load: nothing has started
    sys.stderr.write("skidsteer: interrupted\n")
    sys.exit(130)

sys.exit(main())
