# Mountain car VP uses mountain car's SARSA settings (Table 3 has no row of its own).
defaults: [mountain_car]
