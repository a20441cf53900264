"""The evaluation layer: objectives over designs and contexts, and run-up batches with their metrics."""
