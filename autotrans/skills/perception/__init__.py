"""Point clouds: files, operations, registration, cloud-to-scan and the bin drop point."""
