// radiometry
