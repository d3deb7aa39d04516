from cfdata._entry import cfdata

cfdata()
