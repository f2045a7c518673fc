# The paper's protocol: evolve (training phase), then test the best rules of generation 0 and the last.
name: evolve
checkpoint: true             # checkpoint every generation; rerunning in the same directory resumes
