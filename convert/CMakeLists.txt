# placeholder target filled by the convert stage
