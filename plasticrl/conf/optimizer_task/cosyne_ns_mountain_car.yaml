# Section 3.5: the NS mountain car's population is 100 (mutation 0.3 / 0.3 as CoSyNe's defaults).
population: 100
