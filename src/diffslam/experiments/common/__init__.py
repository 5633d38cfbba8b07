"""What every experiment package uses: run paths and variant names, command-line options, the registry, the
figure-sample writer."""
