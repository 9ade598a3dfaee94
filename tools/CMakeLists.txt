# One thin executable per pipeline step.
