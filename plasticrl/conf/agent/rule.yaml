# Test a given rule (Section 3.4's testing phase): `paper` = the task's Table 4 weights, or a saved rule file.
name: rule
weights: paper
label: null                  # agent label in online.parquet; null: rule_paper / rule_file
