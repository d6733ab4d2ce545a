"""The paper's experiments on the simulated cell: the clip-fixing comparison and its trials."""
