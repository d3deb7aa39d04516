from cftrain.cli import main

main()
