"""Analysis: t-SNE of context vectors and other pictures."""
