// placeholder translation unit, replaced as sim sources land
