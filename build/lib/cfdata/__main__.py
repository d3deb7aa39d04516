from cfdata.cli import main

main()
