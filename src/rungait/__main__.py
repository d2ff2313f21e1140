from rungait.cli import main

main()
