# placeholder target filled by the mesher stage
