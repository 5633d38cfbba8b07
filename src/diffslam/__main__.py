"""`python -m diffslam` runs the command line."""

from diffslam.cli import main

main()
