"""The output layer: matplotlib figures and rerun recordings of what the computation layer finds."""
