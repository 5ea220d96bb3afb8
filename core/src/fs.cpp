// fs
